//! The innermost loops of the psi-statistics on explicit eight-lane vectors, compiled once per
//! instruction set with the widest chosen at run time.
//!
//! The psi2 loops run over points `n` and inducing pairs `p` (N M (M + 1) / 2 terms per view,
//! each an exp and Q-long inner work). Pairs are stored in tiles of [`TILE`] (one AVX-512
//! register; padding pairs carry zero weight) so that a tile's exponents stay in registers
//! across the latent dimensions, and every sum is taken in a fixed order: across points in
//! point order, across pairs in [`TILE`] lane accumulators combined by [`lane_sum`].
//!
//! Each output element (one pair's sums over all points, or one point's sums over all pairs) is
//! produced by one call in one fixed sequence of operations, so splitting the tiles or the
//! points among threads cannot change a bit. The kernels are generic over [`Lanes`], with four
//! implementations: AVX-512 (one register), AVX2 (two), NEON on aarch64 (four) and plain arrays
//! for any other machine. All four perform the same IEEE operations lane by lane, every multiply-add fused (a C
//! library `fma` call where the CPU has none, which rounds identically), so the results are
//! bit-identical whichever runs. Autovectorisation was tried first; the compiler's choice of
//! register width for the same loops changed with the tile size, hence the explicit types.
use super::fastexp::{SHIFTER, exp};

/// Pairs per tile; pair arrays are padded to a multiple of it.
pub(crate) const TILE: usize = 8;
/// Points per block of the psi2 forward pass: the block's exponentials (`NB x TILE`) are kept
/// on the stack between the exp loop and the products with the per-point inputs.
const NB: usize = 64;

/// `n` rounded up to a multiple of [`TILE`].
pub(crate) fn padded(n: usize) -> usize {
    n.div_ceil(TILE) * TILE
}

/// Sum of lane values in a fixed pairwise order.
#[inline(always)]
pub(crate) fn lane_sum(v: &[f64; TILE]) -> f64 {
    ((v[0] + v[4]) + (v[2] + v[6])) + ((v[1] + v[5]) + (v[3] + v[7]))
}

/// Eight `f64` lanes and the operations the kernels use, each lane by lane with IEEE
/// semantics, so that every implementation gives the same bits.
pub(crate) trait Lanes: Copy {
    fn splat(v: f64) -> Self;
    fn load(s: &[f64; TILE]) -> Self;
    fn store(self, s: &mut [f64; TILE]);
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    /// `self * a + b`, one rounding.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// `b - self * a`, one rounding.
    fn neg_mul_add(self, a: Self, b: Self) -> Self;
    /// `if self > o { self } else { o }` (so a NaN in `o` wins).
    fn max(self, o: Self) -> Self;
    /// `if self < o { self } else { o }`.
    fn min(self, o: Self) -> Self;
    /// For `self = x + SHIFTER` holding an integer `k` in its low mantissa bits: `2^k`
    /// (`-1022 <= k <= 1023`).
    fn pow2_of_shifted(self) -> Self;
    /// `self * 2^k` for `k = kf`, an integer in `-1022..=1023` held as a float, with `shifted
    /// = kf + SHIFTER` (as for [`Lanes::pow2_of_shifted`]). The product is exact, or correctly
    /// rounded where it leaves the normal range, so every implementation gives the same bits.
    #[inline(always)]
    fn mul_pow2(self, kf: Self, shifted: Self) -> Self {
        let _ = kf;
        self.mul(shifted.pow2_of_shifted())
    }
    /// 0 in the lanes where `t < bound`, `self` elsewhere.
    fn zero_where_below(self, t: Self, bound: f64) -> Self;
    /// [`lane_sum`] of the lanes.
    #[inline(always)]
    fn sum(self) -> f64 {
        let mut a = [0.0; TILE];
        self.store(&mut a);
        lane_sum(&a)
    }
}

/// Added to the bits of `x + SHIFTER` before the shift by 52: `1023 - bits(SHIFTER)`, so that
/// the sum is `k + 1023`, the biased exponent of `2^k`.
const POW2_BIAS: u64 = 1023u64.wrapping_sub(SHIFTER.to_bits());

/// Plain arrays: the implementation for machines without AVX2 and FMA (or not x86-64).
#[derive(Clone, Copy)]
pub(crate) struct Scalar8([f64; TILE]);

impl Scalar8 {
    #[inline(always)]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Self(std::array::from_fn(|l| f(self.0[l], o.0[l])))
    }
}

impl Lanes for Scalar8 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        Self([v; TILE])
    }
    #[inline(always)]
    fn load(s: &[f64; TILE]) -> Self {
        Self(*s)
    }
    #[inline(always)]
    fn store(self, s: &mut [f64; TILE]) {
        *s = self.0;
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.map2(o, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.map2(o, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.map2(o, |a, b| a * b)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|l| self.0[l].mul_add(a.0[l], b.0[l])))
    }
    #[inline(always)]
    fn neg_mul_add(self, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(|l| {
            (-self.0[l]).mul_add(a.0[l], b.0[l])
        }))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.map2(o, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.map2(o, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn pow2_of_shifted(self) -> Self {
        Self(
            self.0
                .map(|v| f64::from_bits(v.to_bits().wrapping_add(POW2_BIAS) << 52)),
        )
    }
    #[inline(always)]
    fn zero_where_below(self, t: Self, bound: f64) -> Self {
        self.map2(t, |v, t| if t < bound { 0.0 } else { v })
    }
}

/// The x86-64 implementations. Their values are created only inside the kernels that the
/// `widest` and `wide` functions of [`multiversion`] run after checking the CPU, which is what
/// makes the intrinsic calls below sound.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Lanes, POW2_BIAS, TILE};
    use std::arch::x86_64::*;

    #[derive(Clone, Copy)]
    pub(super) struct Avx512(__m512d);

    macro_rules! avx512 {
        ($($body:tt)*) => {
            // SAFETY: only reached on CPUs with AVX-512F and FMA (see the module doc).
            unsafe { $($body)* }
        };
    }

    impl Lanes for Avx512 {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Self(avx512!(_mm512_set1_pd(v)))
        }
        #[inline(always)]
        fn load(s: &[f64; TILE]) -> Self {
            Self(avx512!(_mm512_loadu_pd(s.as_ptr())))
        }
        #[inline(always)]
        fn store(self, s: &mut [f64; TILE]) {
            avx512!(_mm512_storeu_pd(s.as_mut_ptr(), self.0))
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            Self(avx512!(_mm512_add_pd(self.0, o.0)))
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            Self(avx512!(_mm512_sub_pd(self.0, o.0)))
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            Self(avx512!(_mm512_mul_pd(self.0, o.0)))
        }
        #[inline(always)]
        fn mul_add(self, a: Self, b: Self) -> Self {
            Self(avx512!(_mm512_fmadd_pd(self.0, a.0, b.0)))
        }
        #[inline(always)]
        fn neg_mul_add(self, a: Self, b: Self) -> Self {
            Self(avx512!(_mm512_fnmadd_pd(self.0, a.0, b.0)))
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            Self(avx512!(_mm512_max_pd(self.0, o.0)))
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            Self(avx512!(_mm512_min_pd(self.0, o.0)))
        }
        #[inline(always)]
        fn pow2_of_shifted(self) -> Self {
            Self(avx512!({
                let bits = _mm512_add_epi64(
                    _mm512_castpd_si512(self.0),
                    _mm512_set1_epi64(POW2_BIAS as i64),
                );
                _mm512_castsi512_pd(_mm512_slli_epi64::<52>(bits))
            }))
        }
        #[inline(always)]
        fn mul_pow2(self, kf: Self, _shifted: Self) -> Self {
            // One instruction instead of the integer add, shift and multiply.
            Self(avx512!(_mm512_scalef_pd(self.0, kf.0)))
        }
        #[inline(always)]
        fn zero_where_below(self, t: Self, bound: f64) -> Self {
            Self(avx512!({
                let below = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(t.0, _mm512_set1_pd(bound));
                _mm512_mask_blend_pd(below, self.0, _mm512_setzero_pd())
            }))
        }
    }

    #[derive(Clone, Copy)]
    pub(super) struct Avx2([__m256d; 2]);

    macro_rules! avx2 {
        ($($body:tt)*) => {
            // SAFETY: only reached on CPUs with AVX2 and FMA (see the module doc).
            unsafe { $($body)* }
        };
    }

    /// `Self([$f(a.0[0], b.0[0], ..), $f(a.0[1], b.0[1], ..)])`, written out: a closure here
    /// would be a function of its own, compiled without AVX2, into which the intrinsics could
    /// not be inlined (each lane operation would become a call).
    macro_rules! halves {
        ($f:ident($($v:expr),+)) => {
            avx2!(Self([$f($($v.0[0]),+), $f($($v.0[1]),+)]))
        };
    }

    impl Lanes for Avx2 {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            let x = avx2!(_mm256_set1_pd(v));
            Self([x, x])
        }
        #[inline(always)]
        fn load(s: &[f64; TILE]) -> Self {
            avx2!(Self([
                _mm256_loadu_pd(s.as_ptr()),
                _mm256_loadu_pd(s.as_ptr().add(4))
            ]))
        }
        #[inline(always)]
        fn store(self, s: &mut [f64; TILE]) {
            avx2!({
                _mm256_storeu_pd(s.as_mut_ptr(), self.0[0]);
                _mm256_storeu_pd(s.as_mut_ptr().add(4), self.0[1]);
            })
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            halves!(_mm256_add_pd(self, o))
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            halves!(_mm256_sub_pd(self, o))
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            halves!(_mm256_mul_pd(self, o))
        }
        #[inline(always)]
        fn mul_add(self, a: Self, b: Self) -> Self {
            halves!(_mm256_fmadd_pd(self, a, b))
        }
        #[inline(always)]
        fn neg_mul_add(self, a: Self, b: Self) -> Self {
            halves!(_mm256_fnmadd_pd(self, a, b))
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            halves!(_mm256_max_pd(self, o))
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            halves!(_mm256_min_pd(self, o))
        }
        #[inline(always)]
        fn pow2_of_shifted(self) -> Self {
            avx2!({
                let bias = _mm256_set1_epi64x(POW2_BIAS as i64);
                let b0 = _mm256_add_epi64(_mm256_castpd_si256(self.0[0]), bias);
                let b1 = _mm256_add_epi64(_mm256_castpd_si256(self.0[1]), bias);
                Self([
                    _mm256_castsi256_pd(_mm256_slli_epi64::<52>(b0)),
                    _mm256_castsi256_pd(_mm256_slli_epi64::<52>(b1)),
                ])
            })
        }
        #[inline(always)]
        fn zero_where_below(self, t: Self, bound: f64) -> Self {
            avx2!({
                let b = _mm256_set1_pd(bound);
                let below0 = _mm256_cmp_pd::<_CMP_LT_OQ>(t.0[0], b);
                let below1 = _mm256_cmp_pd::<_CMP_LT_OQ>(t.0[1], b);
                Self([
                    _mm256_andnot_pd(below0, self.0[0]),
                    _mm256_andnot_pd(below1, self.0[1]),
                ])
            })
        }
    }
}

/// The aarch64 implementation: four NEON registers of two lanes. NEON is part of every
/// aarch64 CPU's baseline (the target enables it), so it needs no run-time check, and the
/// intrinsics inline into any function.
#[cfg(target_arch = "aarch64")]
mod arm {
    #![allow(unused_unsafe)]
    use super::{Lanes, POW2_BIAS, TILE};
    use std::arch::aarch64::*;

    #[derive(Clone, Copy)]
    pub(super) struct Neon([float64x2_t; 4]);

    macro_rules! neon {
        ($($body:tt)*) => {
            // SAFETY: NEON is in the aarch64 baseline; loads and stores stay inside the
            // eight-lane arrays they are given.
            unsafe { $($body)* }
        };
    }

    impl Neon {
        #[inline(always)]
        fn each(f: impl Fn(usize) -> float64x2_t) -> Self {
            Self(std::array::from_fn(f))
        }
    }

    impl Lanes for Neon {
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Self([neon!(vdupq_n_f64(v)); 4])
        }
        #[inline(always)]
        fn load(s: &[f64; TILE]) -> Self {
            Self::each(|i| neon!(vld1q_f64(s.as_ptr().add(2 * i))))
        }
        #[inline(always)]
        fn store(self, s: &mut [f64; TILE]) {
            for i in 0..4 {
                neon!(vst1q_f64(s.as_mut_ptr().add(2 * i), self.0[i]));
            }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            Self::each(|i| neon!(vaddq_f64(self.0[i], o.0[i])))
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            Self::each(|i| neon!(vsubq_f64(self.0[i], o.0[i])))
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            Self::each(|i| neon!(vmulq_f64(self.0[i], o.0[i])))
        }
        #[inline(always)]
        fn mul_add(self, a: Self, b: Self) -> Self {
            // FMLA: b + self * a, one rounding.
            Self::each(|i| neon!(vfmaq_f64(b.0[i], self.0[i], a.0[i])))
        }
        #[inline(always)]
        fn neg_mul_add(self, a: Self, b: Self) -> Self {
            // FMLS: b - self * a, one rounding.
            Self::each(|i| neon!(vfmsq_f64(b.0[i], self.0[i], a.0[i])))
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // A compare and a select, not FMAX, whose NaN rule differs from the trait's.
            Self::each(|i| neon!(vbslq_f64(vcgtq_f64(self.0[i], o.0[i]), self.0[i], o.0[i])))
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            Self::each(|i| neon!(vbslq_f64(vcltq_f64(self.0[i], o.0[i]), self.0[i], o.0[i])))
        }
        #[inline(always)]
        fn pow2_of_shifted(self) -> Self {
            Self::each(|i| {
                neon!({
                    let bits = vaddq_u64(vreinterpretq_u64_f64(self.0[i]), vdupq_n_u64(POW2_BIAS));
                    vreinterpretq_f64_u64(vshlq_n_u64::<52>(bits))
                })
            })
        }
        #[inline(always)]
        fn zero_where_below(self, t: Self, bound: f64) -> Self {
            Self::each(|i| {
                neon!(vbslq_f64(
                    vcltq_f64(t.0[i], vdupq_n_f64(bound)),
                    vdupq_n_f64(0.0),
                    self.0[i]
                ))
            })
        }
    }
}

/// Per-point inputs of the psi2 loops, with `inv = 1 / (l^2 + 2 S)` and `r = sqrt(inv)`.
#[derive(Clone, Copy)]
pub(crate) struct Psi2Points<'a> {
    /// Latent dimensions.
    pub q: usize,
    /// Points.
    pub n: usize,
    /// Row-major `N x (2Q + 1)`: `[logc, r_1..r_Q, r_1 mu_1..r_Q mu_Q]`, `logc` the log
    /// prefactor of the point's psi2 term.
    pub rows: &'a [f64],
    /// Column-major `N x 2Q`: `[inv mu | inv]`; `None` skips the per-pair products (the
    /// inducing-input gradient does not need them).
    pub ii: Option<&'a [f64]>,
}

/// `logc - sum_k inv_k (mu_k - zbar_kp)^2` for the pairs of one tile (`zt`: the tile's
/// midpoints, one row of lanes per dimension), as `logc - sum_k (r_k mu_k - r_k zbar_kp)^2`.
#[inline(always)]
fn tile_exponent<V: Lanes>(row: &[f64], zt: &[[f64; TILE]], q: usize) -> V {
    // Two dimensions per step (then the odd one): the same chain of operations as one per
    // step, with half the loop overhead. A function, not a closure: a closure would be compiled
    // without the caller's instruction set, and the vector operations not inlined into it.
    #[inline(always)]
    fn step<V: Lanes>(row: &[f64], zt: &[[f64; TILE]], q: usize, k: usize, acc: V) -> V {
        let d = V::splat(row[1 + k]).neg_mul_add(V::load(&zt[k]), V::splat(row[1 + q + k]));
        d.mul_add(d, acc)
    }
    let mut acc = V::splat(0.0);
    let mut k = 0;
    while k + 2 <= q {
        acc = step::<V>(row, zt, q, k + 1, step::<V>(row, zt, q, k, acc));
        k += 2;
    }
    if k < q {
        acc = step::<V>(row, zt, q, k, acc);
    }
    V::splat(row[0]).sub(acc)
}

/// Points per block of the psi2 backward pass: the block's weighted terms are reduced together,
/// so that each load of the midpoints serves all of them.
pub(crate) const PB: usize = 4;

/// `out[t][j] += sum_i e_i[t] c_j[i]` for `T` tiles and `G` columns at once (`T G` independent
/// accumulation chains; each chain's order is that of the points, whatever `T` and `G`).
#[inline(always)]
fn block_products<V: Lanes, const T: usize, const G: usize>(
    e: &[[[f64; TILE]; 2]],
    cols: [&[f64]; G],
    out: &mut [&mut [[f64; TILE]]; T],
    j0: usize,
) {
    let mut acc = [[V::splat(0.0); G]; T];
    for (i, ei) in e.iter().enumerate() {
        for t in 0..T {
            let ev = V::load(&ei[t]);
            for g in 0..G {
                acc[t][g] = ev.mul_add(V::splat(cols[g][i]), acc[t][g]);
            }
        }
    }
    for t in 0..T {
        for g in 0..G {
            let o = &mut out[t][j0 + g];
            V::load(o).add(acc[t][g]).store(o);
        }
    }
}

/// [`forward_impl`] for `T` (1 or 2) tiles at once: `z[t]` the tile's midpoints, `out[t]` its
/// `2Q + 1` sums.
#[inline(always)]
fn forward_tiles<V: Lanes, const T: usize>(
    x: Psi2Points<'_>,
    z: [&[[f64; TILE]]; T],
    mut out: [&mut [[f64; TILE]]; T],
    e: &mut [[[f64; TILE]; 2]; NB],
) {
    let (q, n) = (x.q, x.n);
    let stride = 2 * q + 1;
    for o in out.iter_mut() {
        o.fill([0.0; TILE]);
    }
    let mut s = [V::splat(0.0); T];
    for first in (0..n).step_by(NB) {
        let nb = NB.min(n - first);
        for (i, ei) in e[..nb].iter_mut().enumerate() {
            let row = &x.rows[(first + i) * stride..(first + i + 1) * stride];
            for t in 0..T {
                let v = exp(tile_exponent::<V>(row, z[t], q));
                v.store(&mut ei[t]);
                s[t] = s[t].add(v);
            }
        }
        let Some(ii) = x.ii else { continue };
        let col = |j: usize| &ii[j * n + first..j * n + first + nb];
        let mut j = 0;
        while j + 4 <= 2 * q {
            let cols = [col(j), col(j + 1), col(j + 2), col(j + 3)];
            block_products::<V, T, 4>(&e[..nb], cols, &mut out, 1 + j);
            j += 4;
        }
        if j < 2 * q {
            // 2Q is even, so two columns remain.
            block_products::<V, T, 2>(&e[..nb], [col(j), col(j + 1)], &mut out, 1 + j);
        }
    }
    for t in 0..T {
        s[t].store(&mut out[t][0]);
    }
}

/// For each tile of `zt` (tile-major midpoints, `Q x TILE` per tile) the sums over all points
/// `sum_n e_np` and, with `x.ii`, `sum_n e_np [inv mu | inv]_n`, into `out` (`(2Q + 1) x
/// TILE` per tile), where `e_np = exp(logc_n - sum_k inv_nk (mu_nk - zbar_kp)^2)`. Tiles go
/// two at a time (more independent work per loaded point); a tile's sums do not depend on
/// its partner.
#[inline(always)]
fn forward_impl<V: Lanes>(x: Psi2Points<'_>, zt: &[f64], out: &mut [f64]) {
    let q = x.q;
    let stride = 2 * q + 1;
    let mut e = [[[0.0; TILE]; 2]; NB];
    let zt = zt.as_chunks::<TILE>().0;
    let out = out.as_chunks_mut::<TILE>().0;
    let tiles = out.len() / stride;
    let mut out_pairs = out[..tiles / 2 * 2 * stride].chunks_exact_mut(2 * stride);
    let mut z_pairs = zt.chunks_exact(2 * q);
    for (o, z) in out_pairs.by_ref().zip(z_pairs.by_ref()) {
        let (o0, o1) = o.split_at_mut(stride);
        let (z0, z1) = z.split_at(q);
        forward_tiles::<V, 2>(x, [z0, z1], [o0, o1], &mut e);
    }
    if tiles % 2 == 1 {
        let o = &mut out[(tiles - 1) * stride..tiles * stride];
        let z = &zt[(tiles - 1) * q..tiles * q];
        forward_tiles::<V, 1>(x, [z], [o], &mut e);
    }
}

/// `out[p][g] = sum_t <w_p,t, zj_(j0 + g),t>` for `P` points and `G` rows of `zj` at once.
#[inline(always)]
fn weighted_sums<V: Lanes, const P: usize, const G: usize>(
    w: [&[[f64; TILE]]; P],
    zj: &[[f64; TILE]],
    j0: usize,
    out: &mut [[f64; G]; P],
) {
    let tiles = w[0].len();
    let mut acc = [[V::splat(0.0); G]; P];
    for t in 0..tiles {
        let mut zv = [V::splat(0.0); G];
        for g in 0..G {
            zv[g] = V::load(&zj[(j0 + g) * tiles + t]);
        }
        for p in 0..P {
            let wv = V::load(&w[p][t]);
            for g in 0..G {
                acc[p][g] = wv.mul_add(zv[g], acc[p][g]);
            }
        }
    }
    for p in 0..P {
        for g in 0..G {
            out[p][g] = acc[p][g].sum();
        }
    }
}

/// The moments `sum_p w_p zj_jp` (`j < 2Q`) of `P` points' weighted terms into their rows of
/// `out` (after each row's total).
#[inline(always)]
fn point_moments<V: Lanes, const P: usize>(
    w: [&[[f64; TILE]]; P],
    zj: &[[f64; TILE]],
    q: usize,
    out: &mut [f64],
) {
    let stride = 2 * q + 1;
    let mut buf = [[0.0; 2]; P];
    // Two rows of `zj` at a time (2Q is even): 2P accumulators stay in registers, where four
    // rows at a time spilled some of them to the stack.
    for j in (0..2 * q).step_by(2) {
        weighted_sums::<V, P, 2>(w, zj, j, &mut buf);
        for (p, b) in buf.iter().enumerate() {
            out[p * stride + 1 + j..p * stride + 3 + j].copy_from_slice(b);
        }
    }
}

/// For the points `first..first + out.len() / (2Q + 1)`: the weighted terms `w_p = weight_p
/// e_np` of all pairs (into the scratch `w`, [`PB`] times the padded pair count long) and
/// their sums `[sum_p w_p, sum_p w_p zbar_kp (Q), sum_p w_p zbar_kp^2 (Q)]` into each point's
/// row of `out`. `zt` is the tile-major midpoint array, `zj` the midpoints and their squares
/// dimension by dimension (`2Q x P`). Points go [`PB`] at a time; a point's sums do not depend
/// on the others in its block.
#[inline(always)]
fn backward_impl<V: Lanes>(
    x: Psi2Points<'_>,
    zt: &[f64],
    zj: &[f64],
    weight: &[f64],
    first: usize,
    out: &mut [f64],
    w: &mut [f64],
) {
    let q = x.q;
    let stride = 2 * q + 1;
    let (zt, zj) = (zt.as_chunks::<TILE>().0, zj.as_chunks::<TILE>().0);
    let weight = weight.as_chunks::<TILE>().0;
    let tiles = weight.len();
    let w = &mut w.as_chunks_mut::<TILE>().0[..PB * tiles];
    for (b, ob) in out.chunks_mut(PB * stride).enumerate() {
        let count = ob.len() / stride;
        for (p, wp) in w.chunks_exact_mut(tiles).take(count).enumerate() {
            let i = first + b * PB + p;
            let row = &x.rows[i * stride..(i + 1) * stride];
            let mut s = V::splat(0.0);
            for ((wt, z), g) in wp.iter_mut().zip(zt.chunks_exact(q)).zip(weight) {
                let v = V::load(g).mul(exp(tile_exponent::<V>(row, z, q)));
                v.store(wt);
                s = s.add(v);
            }
            ob[p * stride] = s.sum();
        }
        let wr = |p: usize| &w[p * tiles..(p + 1) * tiles];
        if count == PB {
            point_moments::<V, PB>([wr(0), wr(1), wr(2), wr(3)], zj, q, ob);
        } else {
            for p in 0..count {
                point_moments::<V, 1>([wr(p)], zj, q, &mut ob[p * stride..]);
            }
        }
    }
}

/// The instruction sets the kernels are compiled for, narrowest first.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdLevel {
    /// Plain arrays of eight lanes: any machine.
    Scalar,
    /// Four NEON registers (aarch64, where NEON is always there).
    Neon,
    /// Two AVX2 registers with FMA.
    Avx2,
    /// One AVX-512 register.
    Avx512,
}

impl SimdLevel {
    /// The widest level this CPU runs.
    pub fn detected() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let fma = std::arch::is_x86_feature_detected!("fma");
            if fma && std::arch::is_x86_feature_detected!("avx512f") {
                return SimdLevel::Avx512;
            }
            if fma && std::arch::is_x86_feature_detected!("avx2") {
                return SimdLevel::Avx2;
            }
        }
        #[cfg(target_arch = "aarch64")]
        {
            return SimdLevel::Neon;
        }
        #[allow(unreachable_code)]
        SimdLevel::Scalar
    }

    /// The level the kernels run at: the detected one, or a narrower one asked for by the
    /// environment variable `TACTUS_SIMD` (`scalar`, `avx2`, `avx512`; `neon` on aarch64), so
    /// that one machine can time every path side by side. Asking for more than the CPU has gives what it has; an
    /// unknown value is ignored. Read once.
    pub fn active() -> Self {
        static LEVEL: std::sync::OnceLock<SimdLevel> = std::sync::OnceLock::new();
        *LEVEL.get_or_init(|| {
            let detected = Self::detected();
            let asked = match std::env::var("TACTUS_SIMD").as_deref() {
                Ok("scalar") => Some(SimdLevel::Scalar),
                Ok("avx2") => Some(SimdLevel::Avx2),
                Ok("avx512") => Some(SimdLevel::Avx512),
                Ok("neon") if cfg!(target_arch = "aarch64") => Some(SimdLevel::Neon),
                _ => None,
            };
            // On aarch64 anything but `scalar` gives NEON: the x86 levels sort above it.
            asked.map_or(detected, |a| a.min(detected))
        })
    }
}

/// Defines `$name`, running `$imp` on AVX-512 or AVX2 vectors when the CPU has them (and FMA),
/// on NEON vectors on aarch64, else on plain arrays, at [`SimdLevel::active`].
macro_rules! multiversion {
    ($(#[$doc:meta])* $name:ident => $imp:ident ($($arg:ident : $ty:ty),*)) => {
        $(#[$doc])*
        pub(crate) fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f,avx2,fma")]
                fn widest($($arg: $ty),*) {
                    $imp::<x86::Avx512>($($arg),*)
                }
                #[target_feature(enable = "avx2,fma")]
                fn wide($($arg: $ty),*) {
                    $imp::<x86::Avx2>($($arg),*)
                }
                match SimdLevel::active() {
                    // SAFETY: `active` never exceeds what the CPU was detected to support.
                    SimdLevel::Avx512 => return unsafe { widest($($arg),*) },
                    // SAFETY: as above, AVX2 and FMA are there.
                    SimdLevel::Avx2 => return unsafe { wide($($arg),*) },
                    SimdLevel::Scalar | SimdLevel::Neon => {}
                }
            }
            #[cfg(target_arch = "aarch64")]
            if SimdLevel::active() == SimdLevel::Neon {
                return $imp::<arm::Neon>($($arg),*);
            }
            $imp::<Scalar8>($($arg),*)
        }
    };
}

/// `out[i] = exp(base[i] + alpha x[i])`.
#[inline(always)]
fn exp_affine_impl<V: Lanes>(base: &[f64], alpha: f64, x: &[f64], out: &mut [f64]) {
    out.copy_from_slice(&x[..out.len()]);
    let (full, tail) = out.as_chunks_mut::<TILE>();
    let a = V::splat(alpha);
    let bases = base.as_chunks::<TILE>().0;
    for (c, b) in full.iter_mut().zip(bases) {
        exp(a.mul_add(V::load(c), V::load(b))).store(c);
    }
    if !tail.is_empty() {
        let start = full.len() * TILE;
        let (mut xb, mut bb) = ([0.0; TILE], [0.0; TILE]);
        xb[..tail.len()].copy_from_slice(tail);
        bb[..tail.len()].copy_from_slice(&base[start..start + tail.len()]);
        exp(a.mul_add(V::load(&xb), V::load(&bb))).store(&mut xb);
        tail.copy_from_slice(&xb[..tail.len()]);
    }
}

/// `x[i] = exp(-x[i])`, eight at a time, the tail through a zero-padded block (written out, not
/// through a closure: see the AVX2 lanes).
#[inline(always)]
fn exp_neg_impl<V: Lanes>(x: &mut [f64]) {
    let (full, tail) = x.as_chunks_mut::<TILE>();
    for c in full {
        exp(V::splat(0.0).sub(V::load(c))).store(c);
    }
    if !tail.is_empty() {
        let mut buf = [0.0; TILE];
        buf[..tail.len()].copy_from_slice(tail);
        exp(V::splat(0.0).sub(V::load(&buf))).store(&mut buf);
        tail.copy_from_slice(&buf[..tail.len()]);
    }
}

multiversion!(
    /// `out[i] = exp(base[i] + alpha x[i])`.
    exp_affine => exp_affine_impl(base: &[f64], alpha: f64, x: &[f64], out: &mut [f64])
);

multiversion!(
    /// Overwrites each `x` with `exp(-x)`.
    exp_neg_slice => exp_neg_impl(x: &mut [f64])
);

multiversion!(
    /// Per-pair sums over all points of the psi2 exponentials (see `forward_impl`), for the
    /// tiles in `zt` / `out`.
    psi2_forward => forward_impl(x: Psi2Points<'_>, zt: &[f64], out: &mut [f64])
);

multiversion!(
    /// Per-point sums over all pairs of the weighted psi2 terms (see `backward_impl`).
    psi2_backward => backward_impl(
        x: Psi2Points<'_>,
        zt: &[f64],
        zj: &[f64],
        weight: &[f64],
        first: usize,
        out: &mut [f64],
        w: &mut [f64]
    )
);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernels_run_at_the_widest_level_the_cpu_has_unless_told_otherwise() {
        let active = SimdLevel::active();
        assert!(active <= SimdLevel::detected());
        #[cfg(target_arch = "aarch64")]
        assert_eq!(SimdLevel::detected(), SimdLevel::Neon);
        if std::env::var_os("TACTUS_SIMD").is_none() {
            assert_eq!(active, SimdLevel::detected());
        }
    }

    #[test]
    fn lane_sum_is_the_sum() {
        let v: [f64; TILE] = std::array::from_fn(|i| i as f64 * 0.5);
        assert_eq!(lane_sum(&v), v.iter().sum::<f64>());
        assert_eq!(padded(465), 472);
        assert_eq!(padded(16), 16);
    }

    /// The dispatched kernels (AVX-512 or AVX2 here) and the baseline give the same bits, and
    /// both give the formulas.
    #[test]
    fn dispatched_and_baseline_agree_bitwise() {
        let (q, np, n) = (3, 3 * TILE, 70);
        let stride = 2 * q + 1;
        let mu: Vec<f64> = (0..n * q).map(|i| (i as f64 * 0.37).sin()).collect();
        let inv: Vec<f64> = (0..n * q).map(|i| 0.5 + (i % 4) as f64 * 0.1).collect();
        let logc: Vec<f64> = (0..n).map(|i| -0.1 * (i % 5) as f64).collect();
        let zbar: Vec<f64> = (0..q * np).map(|i| (i as f64 * 0.11).cos()).collect();
        let mut rows = vec![0.0; n * stride];
        let mut ii = vec![0.0; 2 * q * n];
        for i in 0..n {
            rows[i * stride] = logc[i];
            for k in 0..q {
                let r = inv[i * q + k].sqrt();
                rows[i * stride + 1 + k] = r;
                rows[i * stride + 1 + q + k] = r * mu[i * q + k];
                ii[k * n + i] = inv[i * q + k] * mu[i * q + k];
                ii[(q + k) * n + i] = inv[i * q + k];
            }
        }
        // Tile-major and dimension-major midpoints (zbar[k * np + p] is pair p, dimension k).
        let mut zt = vec![0.0; q * np];
        let mut zj = vec![0.0; 2 * q * np];
        for p in 0..np {
            for k in 0..q {
                let v = zbar[k * np + p];
                zt[((p / TILE) * q + k) * TILE + p % TILE] = v;
                zj[k * np + p] = v;
                zj[(q + k) * np + p] = v * v;
            }
        }
        let x = Psi2Points {
            q,
            n,
            rows: &rows,
            ii: Some(&ii),
        };
        let e = |i: usize, p: usize| {
            let mut a = 0.0;
            for k in 0..q {
                let d = mu[i * q + k] - zbar[k * np + p];
                a += d * d * inv[i * q + k];
            }
            (logc[i] - a).exp()
        };
        let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-13 * (1.0 + b.abs()), "{a} {b}");

        let (mut f1, mut f2) = (vec![0.0; np * stride], vec![0.0; np * stride]);
        psi2_forward(x, &zt, &mut f1);
        forward_impl::<Scalar8>(x, &zt, &mut f2);
        assert_eq!(f1, f2);
        for p in 0..np {
            let (t, l) = (p / TILE, p % TILE);
            let at = |j: usize| f1[(t * stride + j) * TILE + l];
            close(at(0), (0..n).map(|i| e(i, p)).sum());
            for j in 0..2 * q {
                close(at(1 + j), (0..n).map(|i| e(i, p) * ii[j * n + i]).sum());
            }
        }

        let weight: Vec<f64> = (0..np).map(|p| 1.0 + (p % 3) as f64).collect();
        let (first, count) = (2, 7);
        let (mut b1, mut b2) = (vec![0.0; count * stride], vec![0.0; count * stride]);
        let (mut w1, mut w2) = (vec![0.0; PB * np], vec![0.0; PB * np]);
        psi2_backward(x, &zt, &zj, &weight, first, &mut b1, &mut w1);
        backward_impl::<Scalar8>(x, &zt, &zj, &weight, first, &mut b2, &mut w2);
        assert_eq!((&b1, &w1), (&b2, &w2));
        for c in 0..count {
            let i = first + c;
            let w = |p: usize| weight[p] * e(i, p);
            close(b1[c * stride], (0..np).map(w).sum());
            for j in 0..2 * q {
                let expect = (0..np).map(|p| w(p) * zj[j * np + p]).sum();
                close(b1[c * stride + 1 + j], expect);
            }
        }
    }
}
