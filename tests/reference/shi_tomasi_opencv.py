#!/usr/bin/env python3
"""Reference values for doorsim's Shi-Tomasi corner detector from OpenCV.

`perception/src/corners.rs`'s tests compare against these numbers: OpenCV's
`cornerMinEigenVal` (block 3, Sobel 3) at a few pixels and `goodFeaturesToTrack`
(20 corners, quality 0.01, minimum distance 5 px) on a synthetic 64 × 48 image that both
sides build from the same formula. Rerun after changing the image:

    python3 -m venv /tmp/cv && /tmp/cv/bin/pip install opencv-python-headless numpy
    /tmp/cv/bin/python tests/reference/shi_tomasi_opencv.py
"""
import cv2
import numpy as np

W, H = 64, 48


def image():
    """Grey 40 background, a 200 rectangle, a 120 triangle and a 2-px checker patch."""
    img = np.full((H, W), 40, np.uint8)
    for v in range(H):
        for u in range(W):
            if 16 <= u < 40 and 12 <= v < 30:
                img[v, u] = 200
            if u >= 44 and v >= 30 and (u - 44) <= (v - 30):
                img[v, u] = 120
            if 4 <= u < 12 and 34 <= v < 42 and ((u // 2 + v // 2) % 2 == 0):
                img[v, u] = 250
    return img


img = image()
eig = cv2.cornerMinEigenVal(img, blockSize=3, ksize=3)
print("// cornerMinEigenVal (u, v, value)")
for u, v in [(16, 12), (39, 29), (16, 29), (28, 12), (28, 20), (44, 30), (6, 36), (0, 0), (63, 47)]:
    print(f"({u}, {v}, {float(eig[v, u])!r}),")
corners = cv2.goodFeaturesToTrack(img, maxCorners=20, qualityLevel=0.01, minDistance=5, blockSize=3)
print("// goodFeaturesToTrack (u, v)")
for c in corners.reshape(-1, 2):
    print(f"({int(c[0])}, {int(c[1])}),")
