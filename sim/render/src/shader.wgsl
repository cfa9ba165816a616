// Grey-level and metric-depth rendering of the extruded doorsim world.
// Target 0 (R8Unorm): shaded grey level. Target 1 (R32Uint): the f32 bits of the depth
// along the optical axis in metres (0 where nothing was drawn), because R32Float is not
// renderable on every backend and depth buffers cannot be copied on GL.

struct Uniforms {
    clip_from_world: mat4x4<f32>,
    optical_from_world: mat4x4<f32>,
    // Direction the directional light travels, world frame (xyz); w unused.
    light_dir: vec4<f32>,
    // ambient, directional strength, exposure, unused.
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> u: Uniforms;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) material: vec2<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) material: vec2<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = u.clip_from_world * vec4<f32>(v.position, 1.0);
    out.world = v.position;
    out.normal = v.normal;
    out.material = v.material;
    return out;
}

// A hash of an integer lattice cell to [0, 1).
fn hash3(c: vec3<f32>) -> f32 {
    let q = fract(c * vec3<f32>(0.1031, 0.1030, 0.0973));
    let d = dot(q, q.yxz + 33.33);
    return fract((q.x + q.y + d) * (q.z + d));
}

struct FragmentOut {
    @location(0) grey: vec4<f32>,
    @location(1) depth_bits: u32,
};

@fragment
fn fs_main(f: VertexOut) -> FragmentOut {
    let n = normalize(f.normal);
    let diffuse = max(dot(n, -u.light_dir.xyz), 0.0);
    // Procedural texture: a 2.5 cm stipple and a slow 40 cm variation, so that faces carry
    // texture while edges and corners stay where the geometry puts them.
    let fine = hash3(floor(f.world * 40.0)) - 0.5;
    let coarse = hash3(floor(f.world * 2.5) + 17.0) - 0.5;
    let texture = 1.0 + f.material.y * (0.6 * fine + 0.4 * coarse);
    let light = u.params.x + u.params.y * diffuse;
    let grey = clamp(f.material.x * light * texture * u.params.z, 0.0, 1.0);
    var out: FragmentOut;
    out.grey = vec4<f32>(grey, 0.0, 0.0, 1.0);
    let optical = u.optical_from_world * vec4<f32>(f.world, 1.0);
    out.depth_bits = bitcast<u32>(optical.z);
    return out;
}
