//! Colour: the sky in several output bands (photopic and scotopic luminance, CIE XYZ, Johnson B,
//! V, R) from a few wavelength nodes.
//!
//! A city's sky at wavelength λ is its lumens times its lamp's spectrum per lumen S(λ) times the
//! response G(λ) of the atmosphere and geometry to light of that wavelength, and G is smooth in
//! λ. The cities that share a lamp form one sky R(λ) = Σ lumens · G(λ), evaluated at a few
//! nodes λₙ (an ordinary [`Scene`] whose atmosphere is at λₙ, so every method, the tables and
//! the GPU render it). Between the nodes ln R is interpolated in ln λ (a polynomial through the
//! nodes): a far city's light falls off exponentially towards the blue, and its logarithm is
//! smooth where R itself is not polynomial. Each band is then ∫ S(λ) R(λ) T_b(λ) dλ on the 1-nm
//! grid, a few hundred operations per pixel. Cities are grouped by lamp, so a colour render
//! costs (nodes) × (one render of all cities).

use crate::scene::Scene;
use serde::Serialize;
use skyglow_model::spectrum::{
    GRID_LEN, Lamp, PHOTOPIC_EFFICACY_LM_PER_W, SCOTOPIC_EFFICACY_LM_PER_W, curves, grid_nm,
};

/// The output bands, in the order of [`BandValues::0`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Band {
    /// CIE 1931 X, cd/m² scale (683 lm/W · ∫ L x̄ dλ).
    X,
    /// CIE 1931 Y: the photopic luminance, cd/m².
    Y,
    /// CIE 1931 Z, cd/m² scale.
    Z,
    /// Scotopic luminance, scotopic cd/m² (1700 lm/W · ∫ L V′ dλ).
    Scotopic,
    /// Johnson-Cousins B: mean spectral radiance over the passband, W m⁻² sr⁻¹ nm⁻¹.
    JohnsonB,
    /// Johnson-Cousins V, as B.
    JohnsonV,
    /// Johnson-Cousins R, as B (the lamp tables end at 780 nm, the R band at 900 nm).
    JohnsonR,
}

/// Number of bands.
pub const BANDS: usize = 7;

/// All bands in order.
pub const ALL_BANDS: [Band; BANDS] = [
    Band::X,
    Band::Y,
    Band::Z,
    Band::Scotopic,
    Band::JohnsonB,
    Band::JohnsonV,
    Band::JohnsonR,
];

impl Band {
    /// A short name for tables and messages.
    pub fn name(self) -> &'static str {
        match self {
            Band::X => "X",
            Band::Y => "photopic",
            Band::Z => "Z",
            Band::Scotopic => "scotopic",
            Band::JohnsonB => "B",
            Band::JohnsonV => "V",
            Band::JohnsonR => "R",
        }
    }

    /// The band's weight on the spectral grid: response × its scale factor.
    fn weight(self, i: usize) -> f64 {
        let c = curves();
        let mean = |t: &[f64; GRID_LEN]| t[i] / t.iter().sum::<f64>();
        match self {
            Band::X => PHOTOPIC_EFFICACY_LM_PER_W * c.x_bar[i],
            Band::Y => PHOTOPIC_EFFICACY_LM_PER_W * c.y_bar[i],
            Band::Z => PHOTOPIC_EFFICACY_LM_PER_W * c.z_bar[i],
            Band::Scotopic => SCOTOPIC_EFFICACY_LM_PER_W * c.scotopic[i],
            Band::JohnsonB => mean(&c.johnson[0]),
            Band::JohnsonV => mean(&c.johnson[1]),
            Band::JohnsonR => mean(&c.johnson[2]),
        }
    }
}

/// How the logarithm of a sky's spectrum is interpolated between the nodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Basis {
    /// One polynomial in ln λ through all nodes (Lagrange).
    Polynomial,
    /// Piecewise linear in ln λ between neighbouring nodes, constant beyond the end nodes (the
    /// dense reference).
    Linear,
}

/// The wavelength nodes and the interpolation between them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Nodes {
    /// The node wavelengths, nm, increasing.
    pub wavelengths_nm: Vec<f64>,
    /// The interpolation.
    pub basis: Basis,
    /// The coordinate the interpolation is polynomial (or linear) in: λ^−q, or ln λ for q = 0.
    /// (The interpolated quantity is ln R in every case.)
    pub coordinate_exponent: f64,
}

/// The default node wavelengths, nm: 5 nodes, Chebyshev-spaced in ln λ over 380–780 nm
/// (`Nodes::chebyshev(5, 380.0, 780.0)`). Their error against the dense reference is measured
/// by `tests/colour.rs` and the `colour_nodes` example, and reported in docs/colour.md: at most
/// [`NODE_ERROR_BOUND`] in every band. Four nodes err by up to 1.9 % (B) for a city 150 km away
/// in hazy air (1.9 % for metal halide), three by up to 7 %.
pub const DEFAULT_NODES_NM: [f64; 5] = [387.0, 441.0, 544.0, 673.0, 766.0];

/// The largest relative error of the default nodes against the dense reference in any band,
/// over the test scenes and lamps (measured 0.250 %, for a 3000 K LED's Z under the far city;
/// `tests/colour.rs` holds it).
pub const NODE_ERROR_BOUND: f64 = 3.0e-3;

/// The default coordinate exponent q (see [`Nodes::coordinate_exponent`]): ln R is a polynomial
/// in λ⁻². Measured against the dense reference, q = 2 beats ln λ (q = 0) and λ^−4.08 for the
/// red-shifted light of far cities by a factor of 5 to 10 at the same nodes.
pub(crate) const DEFAULT_COORDINATE_EXPONENT: f64 = 2.0;

impl Default for Nodes {
    fn default() -> Self {
        Nodes {
            wavelengths_nm: DEFAULT_NODES_NM.to_vec(),
            basis: Basis::Polynomial,
            coordinate_exponent: DEFAULT_COORDINATE_EXPONENT,
        }
    }
}

impl Nodes {
    /// The dense spectral reference: a node every 5 nm from 380 to 780 nm (81 nodes).
    pub(crate) fn dense_reference() -> Nodes {
        Nodes {
            wavelengths_nm: (0..=80).map(|i| 380.0 + 5.0 * i as f64).collect(),
            basis: Basis::Linear,
            coordinate_exponent: DEFAULT_COORDINATE_EXPONENT,
        }
    }

    /// `count` nodes Chebyshev-spaced in ln λ over [`lo_nm`, `hi_nm`] (rounded to whole nm),
    /// polynomial between.
    pub fn chebyshev(count: usize, lo_nm: f64, hi_nm: f64) -> Nodes {
        let (a, b) = (lo_nm.ln(), hi_nm.ln());
        let wavelengths_nm = (0..count)
            .rev()
            .map(|k| {
                let x = ((2 * k + 1) as f64 * std::f64::consts::PI / (2 * count) as f64).cos();
                (0.5 * (a + b) + 0.5 * (b - a) * x).exp().round()
            })
            .collect();
        Nodes {
            wavelengths_nm,
            basis: Basis::Polynomial,
            coordinate_exponent: DEFAULT_COORDINATE_EXPONENT,
        }
    }

    /// φₙ(λ): ln R(λ) ≈ Σₙ φₙ(λ) ln R(λₙ); Σₙ φₙ = 1.
    fn coordinate(&self, wavelength_nm: f64) -> f64 {
        match self.coordinate_exponent {
            0.0 => wavelength_nm.ln(),
            q => -(wavelength_nm / 550.0).powf(-q),
        }
    }

    fn basis_value(&self, n: usize, wavelength_nm: f64) -> f64 {
        let c: Vec<f64> = self
            .wavelengths_nm
            .iter()
            .map(|&w| self.coordinate(w))
            .collect();
        let w = &c;
        let x = self.coordinate(wavelength_nm);
        match self.basis {
            Basis::Polynomial => w
                .iter()
                .enumerate()
                .filter(|&(m, _)| m != n)
                .map(|(_, wm)| (x - wm) / (w[n] - wm))
                .product(),
            Basis::Linear => {
                let last = w.len() - 1;
                let x = x.clamp(w[0], w[last]);
                let (lo, hi) = (n.checked_sub(1).map(|m| w[m]), w.get(n + 1).copied());
                let xn = w[n];
                match (lo, hi) {
                    (Some(lo), _) if x >= lo && x <= xn => (x - lo) / (xn - lo),
                    (_, Some(hi)) if x >= xn && x <= hi => (hi - x) / (hi - xn),
                    (None, _) if x <= xn => 1.0,
                    (_, None) if x >= xn => 1.0,
                    _ => 0.0,
                }
            }
        }
    }
}

/// One wavelength of the spectral grid where a lamp emits: the node weights of the
/// interpolation there, and the band weights S(λ) T_b(λ) dλ.
#[derive(Debug, Clone)]
struct Sample {
    basis: Vec<f64>,
    bands: [f64; BANDS],
}

/// The cities that share one lamp, and the lamp's samples.
#[derive(Debug, Clone)]
pub struct LampGroup {
    /// The lamp.
    pub lamp: Lamp,
    /// Indices of its cities in the scene.
    pub cities: Vec<usize>,
    samples: Vec<Sample>,
}

impl LampGroup {
    fn new(lamp: &Lamp, nodes: &Nodes) -> LampGroup {
        let s = &lamp.watts_per_nm_per_lm;
        let samples = (0..GRID_LEN)
            .filter(|&i| s[i] > 0.0)
            .map(|i| {
                let mut bands = [0.0; BANDS];
                for (b, band) in ALL_BANDS.iter().enumerate() {
                    bands[b] = s[i] * band.weight(i);
                }
                Sample {
                    basis: (0..nodes.wavelengths_nm.len())
                        .map(|n| nodes.basis_value(n, grid_nm(i)))
                        .collect(),
                    bands,
                }
            })
            .collect();
        LampGroup {
            lamp: lamp.clone(),
            cities: Vec::new(),
            samples,
        }
    }

    /// The bands of this group's sky from its node values R(λₙ) (cd/m² per the V-band
    /// convention: lumens × response): ∫ S(λ) R(λ) T_b(λ) dλ with ln R interpolated in ln λ.
    /// The spectrum of a sky falls off exponentially towards the blue where extinction wins (a
    /// far city), which a polynomial in R itself cannot follow; its logarithm is smooth.
    fn bands(&self, node: &[f64]) -> [f64; BANDS] {
        let mut out = [0.0; BANDS];
        if node.iter().all(|&v| v > 0.0) {
            let ln: Vec<f64> = node.iter().map(|v| v.ln()).collect();
            for s in &self.samples {
                let r = s
                    .basis
                    .iter()
                    .zip(&ln)
                    .map(|(p, l)| p * l)
                    .sum::<f64>()
                    .exp();
                for (o, w) in out.iter_mut().zip(&s.bands) {
                    *o += r * w;
                }
            }
        } else if node.iter().any(|&v| v > 0.0) {
            // A node without light (its plan culled every city there): interpolate R itself.
            for s in &self.samples {
                let r = s.basis.iter().zip(node).map(|(p, v)| p * v).sum::<f64>();
                for (o, w) in out.iter_mut().zip(&s.bands) {
                    *o += r.max(0.0) * w;
                }
            }
        }
        out
    }

    /// The largest Σₙ |φₙ(λ)| where the lamp emits: how much the nodes' relative errors can grow
    /// (1 when no basis value is negative).
    fn error_gain(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.basis.iter().map(|p| p.abs()).sum::<f64>())
            .fold(1.0, f64::max)
    }
}

/// What a colour render evaluates: one sky per (lamp group, node), and how the bands combine them.
#[derive(Debug, Clone)]
pub struct ColourPlan {
    /// The nodes.
    pub nodes: Nodes,
    /// The lamp groups, in the order of the cities' first appearance.
    pub groups: Vec<LampGroup>,
}

impl ColourPlan {
    /// The plan for `scene` at `nodes`.
    pub fn new(scene: &Scene, nodes: Nodes) -> ColourPlan {
        let mut groups: Vec<LampGroup> = Vec::new();
        for (i, city) in scene.cities.iter().enumerate() {
            let lamp = city.lamp.as_ref().unwrap_or(&scene.emission.lamp);
            let at = match groups.iter().position(|g| g.lamp.name == lamp.name) {
                Some(at) => at,
                None => {
                    groups.push(LampGroup::new(lamp, &nodes));
                    groups.len() - 1
                }
            };
            groups[at].cities.push(i);
        }
        ColourPlan { nodes, groups }
    }

    /// The number of skies to evaluate: groups × nodes.
    pub fn sky_count(&self) -> usize {
        self.groups.len() * self.nodes.wavelengths_nm.len()
    }

    /// The scene of each sky, group-major: the group's cities only, the atmosphere at the node.
    pub fn node_scenes(&self, scene: &Scene) -> Vec<Scene> {
        let mut out = Vec::with_capacity(self.sky_count());
        for g in &self.groups {
            for &w in &self.nodes.wavelengths_nm {
                let mut s = scene.clone();
                s.cities = g.cities.iter().map(|&i| scene.cities[i].clone()).collect();
                s.atmosphere = scene.atmosphere.at_wavelength(w);
                out.push(s);
            }
        }
        out
    }

    /// The bands from the node skies' luminances (in [`ColourPlan::node_scenes`]'s order).
    pub fn combine(&self, node_luminance: &[f64]) -> BandValues {
        let per_group = self.nodes.wavelengths_nm.len();
        let mut out = [0.0; BANDS];
        for (g, group) in self.groups.iter().enumerate() {
            let b = group.bands(&node_luminance[g * per_group..(g + 1) * per_group]);
            for (o, v) in out.iter_mut().zip(b) {
                *o += v;
            }
        }
        BandValues(out)
    }

    /// How much a relative error of the node skies can grow in a band: the largest Σₙ |φₙ(λ)|
    /// where a lamp of the scene emits.
    pub fn error_gain(&self) -> f64 {
        self.groups
            .iter()
            .map(LampGroup::error_gain)
            .fold(1.0, f64::max)
    }
}

/// The value of every band at one direction, in [`ALL_BANDS`]'s order and units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BandValues(pub [f64; BANDS]);

/// Johnson-Cousins zero-magnitude flux densities, erg s⁻¹ cm⁻² Å⁻¹, for B, V, R: Bessell,
/// Castelli & Plez 1998 (A&A 333:231) Table A2 (Vega-based: α Lyr has V = 0.03). Magnitudes here
/// use energy integration over Bessell 1990's curves, ⟨f_λ⟩ = ∫ f T dλ / ∫ T dλ.
pub(crate) const JOHNSON_ZERO_POINT_ERG_S_CM2_A: [f64; 3] = [6.32e-9, 3.631e-9, 2.177e-9];

/// Square arcseconds in a steradian, (180·3600/π)².
pub(crate) const ARCSEC2_PER_SR: f64 = 4.254_517_029_615_221e10;

/// erg s⁻¹ cm⁻² Å⁻¹ in one W m⁻² nm⁻¹ (10⁷ erg/J · 10⁻⁴ m²/cm² · 10⁻¹ nm/Å).
const ERG_S_CM2_A_PER_W_M2_NM: f64 = 100.0;

impl BandValues {
    /// The value of `band`.
    pub fn get(&self, band: Band) -> f64 {
        self.0[ALL_BANDS.iter().position(|&b| b == band).unwrap_or(0)]
    }

    /// Photopic luminance, cd/m².
    pub fn photopic_cd_m2(&self) -> f64 {
        self.get(Band::Y)
    }

    /// Scotopic luminance, scotopic cd/m².
    pub fn scotopic_cd_m2(&self) -> f64 {
        self.get(Band::Scotopic)
    }

    /// Scotopic over photopic luminance (the S/P ratio of the sky's light; 0 for a dark sky).
    pub fn scotopic_photopic_ratio(&self) -> f64 {
        let p = self.photopic_cd_m2();
        if p > 0.0 {
            self.scotopic_cd_m2() / p
        } else {
            0.0
        }
    }

    /// Johnson B, V, R surface brightness, mag/arcsec² (`None` where the sky is dark).
    pub fn johnson_mag_arcsec2(&self) -> [Option<f64>; 3] {
        let radiance = [
            self.get(Band::JohnsonB),
            self.get(Band::JohnsonV),
            self.get(Band::JohnsonR),
        ];
        let mut out = [None; 3];
        for (k, r) in radiance.iter().enumerate() {
            let flux = r * ERG_S_CM2_A_PER_W_M2_NM / ARCSEC2_PER_SR;
            if flux > 0.0 {
                out[k] = Some(-2.5 * (flux / JOHNSON_ZERO_POINT_ERG_S_CM2_A[k]).log10());
            }
        }
        out
    }

    /// Linear sRGB (IEC 61966-2-1 primaries, D65 white) from X, Y, Z, in the cd/m² scale of Y;
    /// colours outside the sRGB gamut (a sodium line) are clipped at 0.
    pub fn linear_srgb(&self) -> [f64; 3] {
        let (x, y, z) = (self.get(Band::X), self.get(Band::Y), self.get(Band::Z));
        [
            3.240_454_2 * x - 1.537_138_5 * y - 0.498_531_4 * z,
            -0.969_266_0 * x + 1.876_010_8 * y + 0.041_556_0 * z,
            0.055_643_4 * x - 0.204_025_9 * y + 1.057_225_2 * z,
        ]
        .map(|v| v.max(0.0))
    }
}

/// The node skies' luminances in each of `dirs` with `method` (in [`ColourPlan::node_scenes`]'s
/// order): every node sky prepared under its own plan for `views`, evaluated direction by
/// direction (the `eval` command's and the tests' path; images are rendered node by node by the
/// front ends and combined pixel by pixel with [`ColourPlan::combine`]).
pub fn node_values(
    scene: &Scene,
    plan: &ColourPlan,
    views: &crate::plan::Views,
    dirs: &[crate::sky::Direction],
    method: &skyglow_model::methods::Method,
) -> Vec<Vec<f64>> {
    let skies: Vec<crate::sky::Sky> = plan
        .node_scenes(scene)
        .iter()
        .map(|s| {
            let s = with_method_tolerance(s, method);
            crate::sky::Sky::prepare(&s, &crate::plan::RenderPlan::for_method(&s, views, method))
        })
        .collect();
    dirs.iter()
        .map(|&dir| {
            skies
                .iter()
                .map(|sky| sky.eval(dir, method).luminance_cd_m2)
                .collect()
        })
        .collect()
}

/// The bands in each of `dirs`: [`node_values`] combined.
pub fn evaluate(
    scene: &Scene,
    plan: &ColourPlan,
    views: &crate::plan::Views,
    dirs: &[crate::sky::Direction],
    method: &skyglow_model::methods::Method,
) -> Vec<BandValues> {
    node_values(scene, plan, views, dirs, method)
        .iter()
        .map(|v| plan.combine(v))
        .collect()
}

/// The tolerance the node skies are rendered at so that each band keeps `tolerance`: what the
/// node interpolation ([`NODE_ERROR_BOUND`]) leaves of it, and at least half of it. The node
/// skies' errors are taken as correlated across wavelength (the same method on the same
/// geometry, a few percent apart in optical depth), so they carry into a band unchanged;
/// `tests/colour.rs` measures a fast colour render's bands against the reference's to check it
/// (0.18 % at most on the default scene at 1 %).
pub fn node_tolerance(tolerance: f64) -> f64 {
    (tolerance - NODE_ERROR_BOUND).max(0.5 * tolerance)
}

/// A node sky's scene with the fast method's tolerance as its render tolerance (the plan reads
/// the scene's).
fn with_method_tolerance(scene: &Scene, method: &skyglow_model::methods::Method) -> Scene {
    let mut s = scene.clone();
    if let skyglow_model::methods::Method::Fast(p) = method {
        s.render.tolerance = p.tolerance;
    }
    s
}

/// `method` for the node skies of a colour render that promises `tolerance` in every band: the
/// fast method at [`node_tolerance`]; the other methods as they are (the reference's own
/// tolerance is far below the nodes' error, the sampling methods have none).
pub fn node_method(
    method: &skyglow_model::methods::Method,
    tolerance: f64,
) -> skyglow_model::methods::Method {
    let mut m = method.clone();
    if let skyglow_model::methods::Method::Fast(p) = &mut m {
        p.tolerance = node_tolerance(tolerance);
    }
    m
}

/// The worst relative error of `nodes` against [`Nodes::dense_reference`] over `dirs`, per band,
/// for each lamp of `lamps` lighting every city of `scene` (how the node sets were chosen and
/// are tested). The node skies do not depend on the lamp when all cities share one, so they are
/// evaluated once for all lamps.
pub fn node_errors(
    scene: &Scene,
    nodes: &Nodes,
    lamps: &[Lamp],
    dirs: &[crate::sky::Direction],
    method: &skyglow_model::methods::Method,
) -> Vec<[f64; BANDS]> {
    let views = crate::plan::Views::hemisphere();
    let one_lamp = |lamp: &Lamp| {
        let mut s = scene.clone();
        s.emission.lamp = lamp.clone();
        s.cities.iter_mut().for_each(|c| c.lamp = None);
        s
    };
    let base = one_lamp(&Lamp::default());
    let dense = node_values(
        &base,
        &ColourPlan::new(&base, Nodes::dense_reference()),
        &views,
        dirs,
        method,
    );
    let few = node_values(
        &base,
        &ColourPlan::new(&base, nodes.clone()),
        &views,
        dirs,
        method,
    );
    lamps
        .iter()
        .map(|lamp| {
            let s = one_lamp(lamp);
            let (truth, plan) = (
                ColourPlan::new(&s, Nodes::dense_reference()),
                ColourPlan::new(&s, nodes.clone()),
            );
            let mut worst = [0.0f64; BANDS];
            for (d, v) in dense.iter().zip(&few) {
                let (t, g) = (truth.combine(d), plan.combine(v));
                for ((w, t), g) in worst.iter_mut().zip(t.0).zip(g.0) {
                    if t > 0.0 || g > 0.0 {
                        *w = w.max((g / t - 1.0).abs());
                    }
                }
            }
            worst
        })
        .collect()
}

/// The directions the node sets are measured in: the zenith, 45°, and 70°, 85° and 88° from the
/// zenith towards and away from the cities (zenith angle, azimuth in degrees).
pub fn node_test_directions() -> Vec<crate::sky::Direction> {
    [
        (0.0, 0.0),
        (45.0, 30.0),
        (70.0, 0.0),
        (85.0, 0.0),
        (88.0, 180.0),
    ]
    .iter()
    .map(|&(z, a)| crate::sky::Direction::from_degrees(z, a))
    .collect()
}

/// The scenes the default nodes were chosen on and are tested on: the default scene, a clearer
/// one (K = 0.3), and one city of 1,000,000 people 150 km away at K = 2, whose light reaches the
/// observer reddened by haze (the hardest spectrum to interpolate).
pub fn node_test_scenes() -> Vec<(&'static str, Scene)> {
    let mut far = Scene {
        cities: vec![crate::scene::City::point("far", 0.0, 150.0, 1.0e6)],
        ..Scene::default()
    };
    far.atmosphere.k = 2.0;
    let mut clear = Scene::default();
    clear.atmosphere.k = 0.3;
    vec![
        ("default", Scene::default()),
        ("far-150km-K2", far),
        ("default-K0.3", clear),
    ]
}

/// A colour image: the photopic luminance (and the sky mask) and every pixel's bands.
#[derive(Debug, Clone)]
pub struct ColourImage {
    /// Photopic luminance, cd/m², and the sky mask.
    pub image: crate::render::Image,
    /// The bands of each pixel (0 off the sky).
    pub bands: Vec<BandValues>,
    /// Integrand evaluations of all node renders.
    pub evaluations: u64,
    /// The number of node skies rendered.
    pub skies: usize,
}

/// Render `frame` of `scene` in colour at the default nodes: each node sky prepared under its
/// plan for the frame and rendered by `render_node(k, sky, method)` (k counts the node skies;
/// the front end picks the backend), then combined pixel by pixel. `method`'s tolerance is the
/// promise for every band ([`node_method`]). A scene without cities is rendered once, for its
/// sky mask; its bands are 0.
pub fn render_bands<E>(
    scene: &Scene,
    frame: &crate::render::camera::Frame,
    method: &skyglow_model::methods::Method,
    mut render_node: impl FnMut(
        usize,
        &std::sync::Arc<crate::sky::Sky>,
        &skyglow_model::methods::Method,
    ) -> Result<crate::render::Rendered, E>,
) -> Result<ColourImage, E> {
    let plan = ColourPlan::new(scene, Nodes::default());
    let method = node_method(method, scene.render.tolerance);
    let views =
        crate::plan::Views::of_camera(&frame.camera, frame.virtual_width, frame.virtual_height);
    let scenes = if plan.groups.is_empty() {
        vec![scene.clone()]
    } else {
        plan.node_scenes(scene)
    };
    let mut values: Vec<Vec<f32>> = Vec::with_capacity(scenes.len());
    let (mut evaluations, mut in_sky) = (0, vec![false; frame.width * frame.height]);
    for (k, s) in scenes.iter().enumerate() {
        let s = with_method_tolerance(s, &method);
        let plan = crate::plan::RenderPlan::for_method(&s, &views, &method);
        let sky = std::sync::Arc::new(crate::sky::Sky::prepare(&s, &plan));
        let r = render_node(k, &sky, &method)?;
        evaluations += r.evaluations;
        in_sky = r.image.in_sky;
        values.push(r.image.luminance_cd_m2);
    }
    let image = combine_pixels(&plan, frame, in_sky, evaluations, scenes.len(), |i| {
        values.iter().map(|v| f64::from(v[i])).collect()
    });
    Ok(image)
}

/// The colour image of `frame` from each pixel's node skies' luminances (`node_values(pixel)`,
/// in [`ColourPlan::node_scenes`]'s order), combined into the bands.
fn combine_pixels(
    plan: &ColourPlan,
    frame: &crate::render::camera::Frame,
    in_sky: Vec<bool>,
    evaluations: u64,
    skies: usize,
    node_values: impl Fn(usize) -> Vec<f64> + Sync,
) -> ColourImage {
    use rayon::prelude::*;
    let bands: Vec<BandValues> = (0..frame.width * frame.height)
        .into_par_iter()
        .map(|i| plan.combine(&node_values(i)))
        .collect();
    let image = crate::render::Image {
        width: frame.width,
        height: frame.height,
        luminance_cd_m2: bands.iter().map(|b| b.photopic_cd_m2() as f32).collect(),
        in_sky,
    };
    ColourImage {
        image,
        bands,
        evaluations,
        skies,
    }
}

/// [`render_bands`] on the CPU. With the fast method each lamp group's node skies are prepared
/// under one plan (the union of their plans, [`crate::plan::RenderPlan::union`]) and rendered
/// together ([`crate::products::colour_tables::ColourFastSky`]: one table grid and one walk along each
/// line of sight for all nodes, which costs little more than one node); other methods node by
/// node. `progress` sees the rows of all lamp groups in turn; `cancel` is asked between rows.
pub fn render_bands_cpu(
    scene: &Scene,
    frame: &crate::render::camera::Frame,
    method: &skyglow_model::methods::Method,
    progress: crate::render::Progress,
    cancel: crate::render::Cancel,
) -> Result<ColourImage, crate::render::RenderError> {
    use crate::render::RenderError;
    let plan = ColourPlan::new(scene, Nodes::default());
    let node_method = node_method(method, scene.render.tolerance);
    let skyglow_model::methods::Method::Fast(params) = &node_method else {
        return render_by_node(scene, frame, method, progress, cancel);
    };
    if plan.groups.is_empty() {
        return render_by_node(scene, frame, method, progress, cancel);
    }
    let views =
        crate::plan::Views::of_camera(&frame.camera, frame.virtual_width, frame.virtual_height);
    let nodes = plan.nodes.wavelengths_nm.len();
    let scenes = plan.node_scenes(scene);
    let rows = frame.height * plan.groups.len();
    let (mut values, mut in_sky, mut evaluations) = (Vec::new(), Vec::new(), 0);
    for (g, lanes) in scenes.chunks(nodes).enumerate() {
        let lanes: Vec<Scene> = lanes
            .iter()
            .map(|s| with_method_tolerance(s, &node_method))
            .collect();
        let plans: Vec<crate::plan::RenderPlan> = lanes
            .iter()
            .map(|s| crate::plan::RenderPlan::for_method(s, &views, &node_method))
            .collect();
        let Some(union) = crate::plan::RenderPlan::union(&plans) else {
            continue;
        };
        let skies: Vec<crate::sky::Sky> = lanes
            .iter()
            .map(|s| crate::sky::Sky::prepare(s, &union))
            .collect();
        let tabulate = crate::render::tabulates(&skies[0], frame.sky_pixels());
        let fast = crate::products::colour_tables::ColourFastSky::build(&skies, params, tabulate);
        let offset = |done: usize, _: usize| progress(g * frame.height + done, rows);
        let images = crate::render::render_rows_lanes(frame, nodes, &offset, cancel, |dir, out| {
            fast.luminance(dir, out)
        })
        .ok_or(RenderError::Cancelled)?;
        evaluations += images.evaluations + fast.build_evaluations();
        in_sky = images.in_sky;
        values.push(images.values);
    }
    Ok(combine_pixels(
        &plan,
        frame,
        in_sky,
        evaluations,
        plan.sky_count(),
        |i| {
            values
                .iter()
                .flat_map(|v| &v[i * nodes..(i + 1) * nodes])
                .map(|&v| f64::from(v))
                .collect()
        },
    ))
}

/// [`render_bands`] with every node sky rendered on the CPU ([`crate::render::CpuRenderer`]).
fn render_by_node(
    scene: &Scene,
    frame: &crate::render::camera::Frame,
    method: &skyglow_model::methods::Method,
    progress: crate::render::Progress,
    cancel: crate::render::Cancel,
) -> Result<ColourImage, crate::render::RenderError> {
    use crate::render::{CpuRenderer, PreparedRenderer};
    let skies = ColourPlan::new(scene, Nodes::default()).sky_count().max(1);
    render_bands(scene, frame, method, |k, sky, method| {
        let renderer = CpuRenderer::for_frame(sky.clone(), method, frame);
        let offset =
            |done: usize, _: usize| progress(k * frame.height + done, frame.height * skies);
        let mut r = renderer.render(frame, &offset, cancel)?;
        r.evaluations += renderer.setup_evaluations();
        Ok(r)
    })
}
