//! `exp` of several arguments at once, with the bits of the platform's own `f64::exp`.
//!
//! A sweep's runs stepped in lockstep ([`crate::lanes`]) evaluate the friction (28) of every
//! run at the same instant; its `exp(-(q'/ell)^2)` is a tenth of a plant evaluation. The tables a
//! sweep writes must stay the same to the last bit (paper-exp-sine's encoder turns any change of
//! a last bit into a different run), so [`exp_lanes`] may only compute what `f64::exp` computes.
//!
//! On x86-64 Linux with glibc, `f64::exp` is glibc's `exp`, which on a processor with FMA and
//! AVX2 is `__exp_fma`: the algorithm of Arm's optimized-routines (glibc's
//! `sysdeps/ieee754/dbl-64/e_exp.c`, compiled with `-mfma -mavx2`). For `2^-54 <= |x| < 512`:
//!
//! ```text
//! kd    = fma(x, 128/ln 2, shift)            shift = 1.5 * 2^52, so the low bits of kd are k
//! k     = bits(kd);  kd = kd - shift
//! r     = fma(kd, -ln2hi/128, x);  r = fma(kd, -ln2lo/128, r)     |r| <= ln 2 / 256
//! tail  = T[2 (k mod 128)];  scale = bits(T[2 (k mod 128) + 1] + (k << 45))  = 2^(k/128)
//! p     = fma(fma(r, C5, C4), r^2 r^2, fma(fma(r, C3, C2), r^2, tail + r))
//! exp x = fma(scale, p, scale)
//! ```
//!
//! with every `fma` where GCC contracted one (read off `__exp_fma`'s machine code, glibc 2.36)
//! and `T` and `C2..C5` glibc's `__exp_data`. [`exp_lanes`] does the same four lanes at a time
//! with AVX2 and FMA, and hands any argument outside that range (zero, tiny, `|x| >= 512`,
//! infinite, NaN) to `f64::exp` itself. Where its bits could differ from `f64::exp`'s (another
//! processor, another C library or version), it is not used: [`exp_lanes`] checks once, on first
//! use, that the processor has FMA and AVX2 and that it agrees with `f64::exp` bit for bit on
//! 65,536 arguments spread over the range; if not, every lane is `f64::exp`. The tests compare
//! millions of arguments; a sweep's tables are compared byte for byte with the one-run-at-a-time
//! path's in the tests and the benchmark.

use std::sync::OnceLock;

/// `exp(x[i])` for each lane, each with `f64::exp(x[i])`'s bits.
pub fn exp_lanes<const L: usize>(x: [f64; L]) -> [f64; L] {
    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    if vector_agrees() {
        let mut out = [0.0; L];
        let mut chunks = x.chunks_exact(4);
        let mut at = 0;
        for c in &mut chunks {
            // SAFETY: `vector_agrees` checked that the processor has AVX2 and FMA.
            let y = unsafe { avx2::exp4([c[0], c[1], c[2], c[3]]) };
            out[at..at + 4].copy_from_slice(&y);
            at += 4;
        }
        for (o, x) in out[at..].iter_mut().zip(chunks.remainder()) {
            *o = x.exp();
        }
        return out;
    }
    x.map(f64::exp)
}

/// Whether the vector path runs here: FMA and AVX2, and the same bits as `f64::exp` on a spread
/// of arguments (checked once).
pub fn vector_agrees() -> bool {
    static AGREES: OnceLock<bool> = OnceLock::new();
    *AGREES.get_or_init(|| {
        #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
        {
            if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
                return false;
            }
            // 65,536 arguments: log-spaced magnitudes over the whole main path and past it,
            // both signs, each with a spread of mantissas (about a millisecond, once).
            (0..16_384u32).all(|i| {
                let m = (2f64).powf(-60.0 + 70.0 * f64::from(i) / 16_383.0);
                let wiggle = 1.0 + f64::from(i.wrapping_mul(2_654_435_761) >> 8) * 2f64.powi(-24);
                let x = [m, -m, m * wiggle, -m * wiggle];
                // SAFETY: the features were just detected.
                let y = unsafe { avx2::exp4(x) };
                (0..4).all(|j| y[j].to_bits() == x[j].exp().to_bits())
            })
        }
        #[cfg(not(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu")))]
        false
    })
}

/// Whether `x` takes glibc's main path, `2^-54 <= |x| < 512` (its `abstop` test).
fn in_range(x: f64) -> bool {
    let abstop = (x.to_bits() >> 52) & 0x7ff;
    abstop.wrapping_sub(0x3c9) < 0x3f
}

#[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
mod avx2 {
    use super::{in_range, TABLE};
    use std::arch::x86_64::*;

    const INV_LN2_N: f64 = f64::from_bits(0x40671547652b82fe);
    const NEG_LN2_HI_N: f64 = f64::from_bits(0xbf762e42fefa0000);
    const NEG_LN2_LO_N: f64 = f64::from_bits(0xbd0cf79abc9e3b3a);
    const C2: f64 = f64::from_bits(0x3fdffffffffffdbd);
    const C3: f64 = f64::from_bits(0x3fc555555555543c);
    const C4: f64 = f64::from_bits(0x3fa55555cf172b91);
    const C5: f64 = f64::from_bits(0x3f81111167a4d017);
    const SHIFT: f64 = f64::from_bits(0x4338000000000000);

    /// Four `exp`s by glibc's main path; lanes outside it by `f64::exp`.
    #[target_feature(enable = "avx2,fma")]
    pub(super) unsafe fn exp4(x: [f64; 4]) -> [f64; 4] {
        let xv = _mm256_loadu_pd(x.as_ptr());
        let kd = _mm256_fmadd_pd(xv, _mm256_set1_pd(INV_LN2_N), _mm256_set1_pd(SHIFT));
        let ki = _mm256_castpd_si256(kd);
        let kd = _mm256_sub_pd(kd, _mm256_set1_pd(SHIFT));
        let r = _mm256_fmadd_pd(kd, _mm256_set1_pd(NEG_LN2_HI_N), xv);
        let r = _mm256_fmadd_pd(kd, _mm256_set1_pd(NEG_LN2_LO_N), r);
        // idx = 2 (k mod 128): the tail at idx, the scale's bits at idx + 1.
        let idx = _mm256_slli_epi64(_mm256_and_si256(ki, _mm256_set1_epi64x(127)), 1);
        let base = TABLE.as_ptr() as *const f64;
        let tail = _mm256_i64gather_pd::<8>(base, idx);
        let hi = _mm256_i64gather_epi64::<8>(
            TABLE.as_ptr() as *const i64,
            _mm256_add_epi64(idx, _mm256_set1_epi64x(1)),
        );
        let scale = _mm256_castsi256_pd(_mm256_add_epi64(hi, _mm256_slli_epi64(ki, 45)));
        let r2 = _mm256_mul_pd(r, r);
        let a = _mm256_fmadd_pd(r, _mm256_set1_pd(C3), _mm256_set1_pd(C2));
        let b = _mm256_fmadd_pd(r, _mm256_set1_pd(C5), _mm256_set1_pd(C4));
        let s = _mm256_fmadd_pd(a, r2, _mm256_add_pd(tail, r));
        let p = _mm256_fmadd_pd(_mm256_mul_pd(r2, r2), b, s);
        let y = _mm256_fmadd_pd(scale, p, scale);
        let mut out = [0.0; 4];
        _mm256_storeu_pd(out.as_mut_ptr(), y);
        for (o, x) in out.iter_mut().zip(x) {
            if !in_range(x) {
                *o = x.exp();
            }
        }
        out
    }
}

/// glibc's `__exp_data.tab` (Arm optimized-routines' `exp_data.c`, MIT): for k = 0..128,
/// `T[2k]` the bits of the tail `(2^(k/128) - H_k) / H_k` and `T[2k+1]` those of
/// `H_k = round(2^(k/128))` less `k << 45`.
#[cfg_attr(
    not(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu")),
    allow(dead_code)
)]
static TABLE: [u64; 256] = [
    0x0000000000000000,
    0x3ff0000000000000,
    0x3c9b3b4f1a88bf6e,
    0x3feff63da9fb3335,
    0xbc7160139cd8dc5d,
    0x3fefec9a3e778061,
    0xbc905e7a108766d1,
    0x3fefe315e86e7f85,
    0x3c8cd2523567f613,
    0x3fefd9b0d3158574,
    0xbc8bce8023f98efa,
    0x3fefd06b29ddf6de,
    0x3c60f74e61e6c861,
    0x3fefc74518759bc8,
    0x3c90a3e45b33d399,
    0x3fefbe3ecac6f383,
    0x3c979aa65d837b6d,
    0x3fefb5586cf9890f,
    0x3c8eb51a92fdeffc,
    0x3fefac922b7247f7,
    0x3c3ebe3d702f9cd1,
    0x3fefa3ec32d3d1a2,
    0xbc6a033489906e0b,
    0x3fef9b66affed31b,
    0xbc9556522a2fbd0e,
    0x3fef9301d0125b51,
    0xbc5080ef8c4eea55,
    0x3fef8abdc06c31cc,
    0xbc91c923b9d5f416,
    0x3fef829aaea92de0,
    0x3c80d3e3e95c55af,
    0x3fef7a98c8a58e51,
    0xbc801b15eaa59348,
    0x3fef72b83c7d517b,
    0xbc8f1ff055de323d,
    0x3fef6af9388c8dea,
    0x3c8b898c3f1353bf,
    0x3fef635beb6fcb75,
    0xbc96d99c7611eb26,
    0x3fef5be084045cd4,
    0x3c9aecf73e3a2f60,
    0x3fef54873168b9aa,
    0xbc8fe782cb86389d,
    0x3fef4d5022fcd91d,
    0x3c8a6f4144a6c38d,
    0x3fef463b88628cd6,
    0x3c807a05b0e4047d,
    0x3fef3f49917ddc96,
    0x3c968efde3a8a894,
    0x3fef387a6e756238,
    0x3c875e18f274487d,
    0x3fef31ce4fb2a63f,
    0x3c80472b981fe7f2,
    0x3fef2b4565e27cdd,
    0xbc96b87b3f71085e,
    0x3fef24dfe1f56381,
    0x3c82f7e16d09ab31,
    0x3fef1e9df51fdee1,
    0xbc3d219b1a6fbffa,
    0x3fef187fd0dad990,
    0x3c8b3782720c0ab4,
    0x3fef1285a6e4030b,
    0x3c6e149289cecb8f,
    0x3fef0cafa93e2f56,
    0x3c834d754db0abb6,
    0x3fef06fe0a31b715,
    0x3c864201e2ac744c,
    0x3fef0170fc4cd831,
    0x3c8fdd395dd3f84a,
    0x3feefc08b26416ff,
    0xbc86a3803b8e5b04,
    0x3feef6c55f929ff1,
    0xbc924aedcc4b5068,
    0x3feef1a7373aa9cb,
    0xbc9907f81b512d8e,
    0x3feeecae6d05d866,
    0xbc71d1e83e9436d2,
    0x3feee7db34e59ff7,
    0xbc991919b3ce1b15,
    0x3feee32dc313a8e5,
    0x3c859f48a72a4c6d,
    0x3feedea64c123422,
    0xbc9312607a28698a,
    0x3feeda4504ac801c,
    0xbc58a78f4817895b,
    0x3feed60a21f72e2a,
    0xbc7c2c9b67499a1b,
    0x3feed1f5d950a897,
    0x3c4363ed60c2ac11,
    0x3feece086061892d,
    0x3c9666093b0664ef,
    0x3feeca41ed1d0057,
    0x3c6ecce1daa10379,
    0x3feec6a2b5c13cd0,
    0x3c93ff8e3f0f1230,
    0x3feec32af0d7d3de,
    0x3c7690cebb7aafb0,
    0x3feebfdad5362a27,
    0x3c931dbdeb54e077,
    0x3feebcb299fddd0d,
    0xbc8f94340071a38e,
    0x3feeb9b2769d2ca7,
    0xbc87deccdc93a349,
    0x3feeb6daa2cf6642,
    0xbc78dec6bd0f385f,
    0x3feeb42b569d4f82,
    0xbc861246ec7b5cf6,
    0x3feeb1a4ca5d920f,
    0x3c93350518fdd78e,
    0x3feeaf4736b527da,
    0x3c7b98b72f8a9b05,
    0x3feead12d497c7fd,
    0x3c9063e1e21c5409,
    0x3feeab07dd485429,
    0x3c34c7855019c6ea,
    0x3feea9268a5946b7,
    0x3c9432e62b64c035,
    0x3feea76f15ad2148,
    0xbc8ce44a6199769f,
    0x3feea5e1b976dc09,
    0xbc8c33c53bef4da8,
    0x3feea47eb03a5585,
    0xbc845378892be9ae,
    0x3feea34634ccc320,
    0xbc93cedd78565858,
    0x3feea23882552225,
    0x3c5710aa807e1964,
    0x3feea155d44ca973,
    0xbc93b3efbf5e2228,
    0x3feea09e667f3bcd,
    0xbc6a12ad8734b982,
    0x3feea012750bdabf,
    0xbc6367efb86da9ee,
    0x3fee9fb23c651a2f,
    0xbc80dc3d54e08851,
    0x3fee9f7df9519484,
    0xbc781f647e5a3ecf,
    0x3fee9f75e8ec5f74,
    0xbc86ee4ac08b7db0,
    0x3fee9f9a48a58174,
    0xbc8619321e55e68a,
    0x3fee9feb564267c9,
    0x3c909ccb5e09d4d3,
    0x3feea0694fde5d3f,
    0xbc7b32dcb94da51d,
    0x3feea11473eb0187,
    0x3c94ecfd5467c06b,
    0x3feea1ed0130c132,
    0x3c65ebe1abd66c55,
    0x3feea2f336cf4e62,
    0xbc88a1c52fb3cf42,
    0x3feea427543e1a12,
    0xbc9369b6f13b3734,
    0x3feea589994cce13,
    0xbc805e843a19ff1e,
    0x3feea71a4623c7ad,
    0xbc94d450d872576e,
    0x3feea8d99b4492ed,
    0x3c90ad675b0e8a00,
    0x3feeaac7d98a6699,
    0x3c8db72fc1f0eab4,
    0x3feeace5422aa0db,
    0xbc65b6609cc5e7ff,
    0x3feeaf3216b5448c,
    0x3c7bf68359f35f44,
    0x3feeb1ae99157736,
    0xbc93091fa71e3d83,
    0x3feeb45b0b91ffc6,
    0xbc5da9b88b6c1e29,
    0x3feeb737b0cdc5e5,
    0xbc6c23f97c90b959,
    0x3feeba44cbc8520f,
    0xbc92434322f4f9aa,
    0x3feebd829fde4e50,
    0xbc85ca6cd7668e4b,
    0x3feec0f170ca07ba,
    0x3c71affc2b91ce27,
    0x3feec49182a3f090,
    0x3c6dd235e10a73bb,
    0x3feec86319e32323,
    0xbc87c50422622263,
    0x3feecc667b5de565,
    0x3c8b1c86e3e231d5,
    0x3feed09bec4a2d33,
    0xbc91bbd1d3bcbb15,
    0x3feed503b23e255d,
    0x3c90cc319cee31d2,
    0x3feed99e1330b358,
    0x3c8469846e735ab3,
    0x3feede6b5579fdbf,
    0xbc82dfcd978e9db4,
    0x3feee36bbfd3f37a,
    0x3c8c1a7792cb3387,
    0x3feee89f995ad3ad,
    0xbc907b8f4ad1d9fa,
    0x3feeee07298db666,
    0xbc55c3d956dcaeba,
    0x3feef3a2b84f15fb,
    0xbc90a40e3da6f640,
    0x3feef9728de5593a,
    0xbc68d6f438ad9334,
    0x3feeff76f2fb5e47,
    0xbc91eee26b588a35,
    0x3fef05b030a1064a,
    0x3c74ffd70a5fddcd,
    0x3fef0c1e904bc1d2,
    0xbc91bdfbfa9298ac,
    0x3fef12c25bd71e09,
    0x3c736eae30af0cb3,
    0x3fef199bdd85529c,
    0x3c8ee3325c9ffd94,
    0x3fef20ab5fffd07a,
    0x3c84e08fd10959ac,
    0x3fef27f12e57d14b,
    0x3c63cdaf384e1a67,
    0x3fef2f6d9406e7b5,
    0x3c676b2c6c921968,
    0x3fef3720dcef9069,
    0xbc808a1883ccb5d2,
    0x3fef3f0b555dc3fa,
    0xbc8fad5d3ffffa6f,
    0x3fef472d4a07897c,
    0xbc900dae3875a949,
    0x3fef4f87080d89f2,
    0x3c74a385a63d07a7,
    0x3fef5818dcfba487,
    0xbc82919e2040220f,
    0x3fef60e316c98398,
    0x3c8e5a50d5c192ac,
    0x3fef69e603db3285,
    0x3c843a59ac016b4b,
    0x3fef7321f301b460,
    0xbc82d52107b43e1f,
    0x3fef7c97337b9b5f,
    0xbc892ab93b470dc9,
    0x3fef864614f5a129,
    0x3c74b604603a88d3,
    0x3fef902ee78b3ff6,
    0x3c83c5ec519d7271,
    0x3fef9a51fbc74c83,
    0xbc8ff7128fd391f0,
    0x3fefa4afa2a490da,
    0xbc8dae98e223747d,
    0x3fefaf482d8e67f1,
    0x3c8ec3bc41aa2008,
    0x3fefba1bee615a27,
    0x3c842b94c3a9eb32,
    0x3fefc52b376bba97,
    0x3c8a64a931d185ee,
    0x3fefd0765b6e4540,
    0xbc8e37bae43be3ed,
    0x3fefdbfdad9cbe14,
    0x3c77893b4d91cd9d,
    0x3fefe7c1819e90d8,
    0x3c5305c14160cc89,
    0x3feff3c22b8f71f1,
];

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn same_bits<const L: usize>(x: [f64; L]) {
        let y = exp_lanes(x);
        for i in 0..L {
            let want = x[i].exp();
            assert!(
                y[i].to_bits() == want.to_bits() || (y[i].is_nan() && want.is_nan()),
                "exp({:e}) = {:e}, f64::exp says {:e}",
                x[i],
                y[i],
                want
            );
        }
    }

    #[test]
    fn every_lane_is_f64_exp_to_the_last_bit() {
        // Where it runs: say so, so that a log shows which path the other tests exercised.
        eprintln!("vector exp in use: {}", vector_agrees());
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // The friction's arguments -(q'/ell)^2, q' up to 10 rad/s and ell = 0.1: [-1e4, 0].
        for _ in 0..500_000 {
            let v: f64 = rng.gen_range(-10.0..10.0) / 0.1;
            let w: f64 = rng.gen_range(-0.3..0.3) / 0.1;
            same_bits([-(v * v), -(w * w), -(v * w).abs(), rng.gen_range(-1.0..1.0)]);
        }
        // Every magnitude from 2^-70 to 2^12, both signs.
        for _ in 0..500_000 {
            let m = rng.gen_range(-70.0..12.0f64).exp2();
            same_bits([m, -m, m * rng.gen_range(0.5..1.0), -m * 0.999]);
        }
        // The edges of the main path and past them; the odd lanes of a width that is not a
        // multiple of four.
        let edges = [
            0.0,
            -0.0,
            2f64.powi(-54),
            -(2f64.powi(-54)),
            f64::MIN_POSITIVE,
            511.9,
            -511.9,
            512.0,
            -512.0,
            709.78,
            709.79,
            -708.4,
            -745.1,
            -746.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            1e-300,
            -1e-310,
        ];
        for w in edges.windows(3) {
            same_bits([w[0], w[1], w[2]]);
        }
        same_bits(edges);
        same_bits::<1>([0.5]);
    }

    /// On the processors this project runs on (x86-64 with AVX2 and FMA, Debian's glibc) the
    /// vector path must be the one in use, or the lockstep sweep gains nothing: a C library
    /// whose `exp` another version changed fails here, by name, rather than going slow unseen.
    #[test]
    #[cfg(all(target_arch = "x86_64", target_os = "linux", target_env = "gnu"))]
    fn the_vector_path_is_glibcs_exp_here() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for _ in 0..1_000_000 {
            let x = [
                -rng.gen_range(0.0..512.0f64),
                rng.gen_range(-512.0..512.0),
                -rng.gen_range(-60.0..9.0f64).exp2(),
                rng.gen_range(-60.0..9.0f64).exp2(),
            ];
            // SAFETY: the features were just detected.
            let y = unsafe { avx2::exp4(x) };
            for i in 0..4 {
                assert_eq!(y[i].to_bits(), x[i].exp().to_bits(), "exp({:e})", x[i]);
            }
        }
        assert!(
            vector_agrees(),
            "this glibc's exp is not __exp_fma of glibc 2.36: the vector path is off"
        );
    }

    #[test]
    fn the_table_holds_two_to_the_k_over_128() {
        for k in 0..128u64 {
            let h = f64::from_bits(TABLE[2 * k as usize + 1] + (k << 45));
            let exact = (k as f64 / 128.0).exp2();
            assert!((h - exact).abs() <= exact * f64::EPSILON, "k = {k}");
            let tail = f64::from_bits(TABLE[2 * k as usize]);
            assert!(
                tail.abs() < f64::EPSILON,
                "k = {k}: the tail is a last-bit correction"
            );
        }
    }
}
