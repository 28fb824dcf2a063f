//! Quadrature rules: Gauss–Legendre of any order (computed once, cached) and an adaptive
//! Gauss–Kronrod (G10/K21) integrator with an honest error estimate.

use std::collections::BinaryHeap;
use std::sync::OnceLock;

/// The largest Gauss–Legendre order kept in the cache.
pub const MAX_GAUSS_LEGENDRE_ORDER: usize = 96;

/// Nodes and weights of an n-point Gauss–Legendre rule on [−1, 1].
#[derive(Debug, Clone)]
pub struct GaussLegendre {
    /// Abscissae in [−1, 1], increasing.
    pub nodes: Vec<f64>,
    /// Weights, summing to 2.
    pub weights: Vec<f64>,
}

impl GaussLegendre {
    /// Compute the rule by Newton iteration on the Legendre polynomial P_n.
    fn compute(n: usize) -> Self {
        let mut nodes = vec![0.0; n];
        let mut weights = vec![0.0; n];
        for i in 0..n.div_ceil(2) {
            // Tricomi's initial guess for the i-th root, then Newton.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                let (p, d) = legendre_and_derivative(n, x);
                dp = d;
                let dx = p / d;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            let (_, d) = legendre_and_derivative(n, x);
            if d != 0.0 {
                dp = d;
            }
            let w = 2.0 / ((1.0 - x * x) * dp * dp);
            nodes[i] = -x;
            nodes[n - 1 - i] = x;
            weights[i] = w;
            weights[n - 1 - i] = w;
        }
        if n % 2 == 1 {
            nodes[n / 2] = 0.0;
        }
        GaussLegendre { nodes, weights }
    }

    /// The cached n-point rule, 1 ≤ n ≤ [`MAX_GAUSS_LEGENDRE_ORDER`] (n is clamped into that range).
    pub fn of_order(n: usize) -> &'static GaussLegendre {
        static RULES: OnceLock<Vec<GaussLegendre>> = OnceLock::new();
        let rules = RULES.get_or_init(|| {
            (1..=MAX_GAUSS_LEGENDRE_ORDER)
                .map(GaussLegendre::compute)
                .collect()
        });
        &rules[n.clamp(1, MAX_GAUSS_LEGENDRE_ORDER) - 1]
    }

    /// ∫_a^b f with this rule.
    pub fn integrate(&self, a: f64, b: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let mut sum = 0.0;
        for (x, w) in self.nodes.iter().zip(&self.weights) {
            sum += w * f(mid + half * x);
        }
        sum * half
    }
}

fn legendre_and_derivative(n: usize, x: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, x);
    if n == 0 {
        return (1.0, 0.0);
    }
    for k in 2..=n {
        let k = k as f64;
        let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
    }
    let n = n as f64;
    let d = n * (x * p1 - p0) / (x * x - 1.0);
    (p1, d)
}

/// Kronrod abscissae of the 21-point rule (QUADPACK qk21), positive half, decreasing, 0 last.
#[expect(
    clippy::excessive_precision,
    reason = "QUADPACK's published digits, kept as published"
)]
const XGK21: [f64; 11] = [
    0.995_657_163_025_808_080_735_527_280_689,
    0.973_906_528_517_171_720_077_964_012_084,
    0.930_157_491_355_708_226_001_207_180_060,
    0.865_063_366_688_984_510_732_096_688_423,
    0.780_817_726_586_416_897_063_717_578_345,
    0.679_409_568_299_024_406_234_327_365_115,
    0.562_757_134_668_604_683_339_000_099_273,
    0.433_395_394_129_247_190_799_265_943_166,
    0.294_392_862_701_460_198_131_126_603_104,
    0.148_874_338_981_631_210_884_826_001_130,
    0.0,
];
/// Kronrod weights matching [`XGK21`].
#[expect(
    clippy::excessive_precision,
    reason = "QUADPACK's published digits, kept as published"
)]
const WGK21: [f64; 11] = [
    0.011_694_638_867_371_874_278_064_396_062,
    0.032_558_162_307_964_727_478_818_972_459,
    0.054_755_896_574_351_996_031_381_300_245,
    0.075_039_674_810_919_952_767_043_140_916,
    0.093_125_454_583_697_605_535_065_465_083,
    0.109_387_158_802_297_641_899_210_590_326,
    0.123_491_976_262_065_851_077_208_175_037,
    0.134_709_217_311_473_325_928_054_001_772,
    0.142_775_938_577_060_080_797_094_273_139,
    0.147_739_104_901_338_491_374_841_515_972,
    0.149_445_554_002_916_905_664_936_468_390,
];
/// Weights of the embedded 10-point Gauss rule, at XGK21[1], XGK21[3], …, XGK21[9].
#[expect(
    clippy::excessive_precision,
    reason = "QUADPACK's published digits, kept as published"
)]
const WG10: [f64; 5] = [
    0.066_671_344_308_688_137_593_568_809_893,
    0.149_451_349_150_580_593_145_776_339_658,
    0.219_086_362_515_982_043_995_534_934_228,
    0.269_266_719_309_996_355_091_226_921_569,
    0.295_524_224_714_752_870_173_892_994_651,
];

/// One Gauss–Kronrod panel: the K21 value and |K21 − G10| as its error estimate (a deliberately
/// conservative estimate: it bounds the error of the 10-point rule, and K21 is far more accurate).
pub fn gauss_kronrod_21(a: f64, b: f64, f: &mut impl FnMut(f64) -> f64) -> (f64, f64) {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let fc = f(mid);
    let mut kronrod = fc * WGK21[10];
    let mut gauss = 0.0;
    for j in 0..10 {
        let dx = half * XGK21[j];
        let pair = f(mid - dx) + f(mid + dx);
        kronrod += WGK21[j] * pair;
        if j % 2 == 1 {
            gauss += WG10[j / 2] * pair;
        }
    }
    let k = kronrod * half;
    let g = gauss * half;
    (k, (k - g).abs())
}

/// The result of an adaptive integration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Integral {
    /// The estimate of the integral.
    pub value: f64,
    /// An estimate of its absolute error.
    pub error: f64,
    /// How many times the integrand was evaluated.
    pub evaluations: u64,
}

#[derive(Debug, Clone, Copy)]
struct Panel {
    a: f64,
    b: f64,
    value: f64,
    error: f64,
}

impl PartialEq for Panel {
    fn eq(&self, other: &Self) -> bool {
        self.error == other.error
    }
}
impl Eq for Panel {}
impl PartialOrd for Panel {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Panel {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.error.total_cmp(&other.error)
    }
}

/// A globally adaptive Gauss–Kronrod integrator over a union of panels that can grow (new panels
/// are added for the tail of an infinite range). It always bisects the panel with the largest
/// error estimate until the summed estimate meets `max(abs_tol, rel_tol · |value|)`.
pub struct AdaptiveIntegrator {
    heap: BinaryHeap<Panel>,
    value: f64,
    error: f64,
    evaluations: u64,
    max_panels: usize,
}

impl AdaptiveIntegrator {
    /// An empty integrator that splits into at most `max_panels` panels.
    pub fn new(max_panels: usize) -> Self {
        AdaptiveIntegrator {
            heap: BinaryHeap::new(),
            value: 0.0,
            error: 0.0,
            evaluations: 0,
            max_panels,
        }
    }

    /// Add the panels between consecutive `breakpoints` (which must be increasing).
    pub fn add_panels(&mut self, breakpoints: &[f64], f: &mut impl FnMut(f64) -> f64) {
        for w in breakpoints.windows(2) {
            if w[1] > w[0] {
                self.add_panel(w[0], w[1], f);
            }
        }
    }

    fn add_panel(&mut self, a: f64, b: f64, f: &mut impl FnMut(f64) -> f64) {
        let (value, error) = gauss_kronrod_21(a, b, f);
        self.evaluations += 21;
        self.value += value;
        self.error += error;
        self.heap.push(Panel { a, b, value, error });
    }

    /// The current estimate.
    pub fn value(&self) -> f64 {
        self.value
    }

    /// Refine until `error ≤ max(abs_tol, rel_tol |value|)`, or no panel can be split further.
    pub fn refine(&mut self, rel_tol: f64, abs_tol: f64, f: &mut impl FnMut(f64) -> f64) {
        while self.error > abs_tol.max(rel_tol * self.value.abs())
            && self.heap.len() < self.max_panels
        {
            let Some(worst) = self.heap.pop() else { break };
            let mid = 0.5 * (worst.a + worst.b);
            if !(mid > worst.a && mid < worst.b) {
                // Cannot split below floating-point resolution; keep it and stop.
                self.heap.push(worst);
                break;
            }
            self.value -= worst.value;
            self.error -= worst.error;
            self.add_panel(worst.a, mid, f);
            self.add_panel(mid, worst.b, f);
        }
        // Re-sum to shed the rounding drift of the running totals.
        self.value = self.heap.iter().map(|p| p.value).sum();
        self.error = self.heap.iter().map(|p| p.error).sum();
    }

    /// The result so far.
    pub fn result(&self) -> Integral {
        Integral {
            value: self.value,
            error: self.error,
            evaluations: self.evaluations,
        }
    }
}

/// ∫_a^b f adaptively to `max(abs_tol, rel_tol |I|)`, with breakpoints (increasing, inside [a, b]).
pub fn integrate_adaptive(
    breakpoints: &[f64],
    rel_tol: f64,
    abs_tol: f64,
    max_panels: usize,
    mut f: impl FnMut(f64) -> f64,
) -> Integral {
    let mut integrator = AdaptiveIntegrator::new(max_panels);
    integrator.add_panels(breakpoints, &mut f);
    integrator.refine(rel_tol, abs_tol, &mut f);
    integrator.result()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_of_degree_2n_minus_1_exactly() {
        for n in [1usize, 2, 5, 12, 48, 96] {
            let rule = GaussLegendre::of_order(n);
            let deg = 2 * n - 1;
            let got = rule.integrate(0.0, 1.0, |x| x.powi(deg as i32));
            let want = 1.0 / (deg as f64 + 1.0);
            assert!((got - want).abs() < 1e-13, "n={n}: {got} vs {want}");
            let wsum: f64 = rule.weights.iter().sum();
            assert!((wsum - 2.0).abs() < 1e-13);
        }
    }

    #[test]
    fn kronrod_21_is_exact_to_degree_31_and_gauss_10_to_degree_19() {
        let mut f31 = |x: f64| x.powi(30) + x.powi(31);
        let (k, _) = gauss_kronrod_21(0.0, 1.0, &mut f31);
        assert!((k - (1.0 / 31.0 + 1.0 / 32.0)).abs() < 1e-14);
        let mut f19 = |x: f64| x.powi(19) + 3.0 * x.powi(18);
        let (k, e) = gauss_kronrod_21(0.0, 1.0, &mut f19);
        assert!((k - (1.0 / 20.0 + 3.0 / 19.0)).abs() < 1e-14);
        assert!(
            e < 1e-14,
            "G10 is exact for degree 19, so the estimate is ~0: {e}"
        );
    }

    #[test]
    fn adaptive_integration_meets_its_tolerance_on_a_sharp_peak() {
        // ∫_0^10 w / (w² + (x−3)²) dx with w = 1e-5: an almost-delta peak at a breakpoint.
        let w = 1e-5;
        let f = |x: f64| w / (w * w + (x - 3.0) * (x - 3.0));
        let exact = (7.0 / w).atan() + (3.0 / w).atan();
        let r = integrate_adaptive(&[0.0, 3.0, 10.0], 1e-10, 0.0, 10_000, f);
        assert!(
            (r.value - exact).abs() < 1e-9 * exact,
            "{} vs {exact}",
            r.value
        );
        assert!(r.error >= (r.value - exact).abs());
    }
}
