use candle_core::{DType, Device, Tensor};
use doorsim_learned::*;
use rand::SeedableRng;
fn main() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let net = DoorCnn::new(CnnConfig::default(), &mut rng).unwrap();
    let h = Tensor::randn(0f32, 1.0, (256, 3, 150), &Device::Cpu).unwrap();
    let a = Tensor::zeros((256, 11), DType::F32, &Device::Cpu).unwrap();
    let t = Tensor::zeros((256, 6), DType::F32, &Device::Cpu).unwrap();
    for _ in 0..3 {
        let s = std::time::Instant::now();
        let out = net.forward(&h, &a).unwrap();
        let f = s.elapsed();
        let loss = (out - &t).unwrap().sqr().unwrap().mean_all().unwrap();
        let s2 = std::time::Instant::now();
        let g = loss.backward().unwrap();
        println!(
            "fwd {:?} bwd {:?} grads {}",
            f,
            s2.elapsed(),
            g.get_ids().count()
        );
    }
}
