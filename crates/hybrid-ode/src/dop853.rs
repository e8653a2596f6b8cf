//! DOP853: tableau, adaptive stepper, 7th-order dense output, and the event loop.
//!
//! Stage indices follow SciPy's `dop853_coefficients.py` (0-based): stages `0..12` are
//! the method, index `12` is the FSAL evaluation `f(t + h, y_new)` (its `A` row is `B`),
//! and `13..16` are the three extra stages of the dense output.

use super::locate::{self, Bracket};
use super::{
    Direction, GuardSpec, HybridOde, IntegrateError, MAX_GUARDS, SIMULTANEOUS_EVENT_WINDOW,
    SegmentEnd, Stats, StepRegion, StopCause, Tolerances,
};

/// The DOP853 coefficients, copied from SciPy's
/// `scipy/integrate/_ivp/dop853_coefficients.py` (which takes them from Hairer's
/// `dop853.f`). Each row lists its non-zero entries as `(stage index, coefficient)`.
#[allow(clippy::excessive_precision)]
mod tableau {
    /// Nodes `c_i` for stages 0..16 (index 12 is the FSAL point `c = 1`).
    pub(super) const C: [f64; 16] = [
        0.0,
        0.526001519587677318785587544488e-01,
        0.789002279381515978178381316732e-01,
        0.118350341907227396726757197510,
        0.281649658092772603273242802490,
        0.333333333333333333333333333333,
        0.25,
        0.307692307692307692307692307692,
        0.651282051282051282051282051282,
        0.6,
        0.857142857142857142857142857142,
        1.0,
        1.0,
        0.1,
        0.2,
        0.777777777777777777777777777778,
    ];

    pub(super) const A1: [(usize, f64); 1] = [(0, 5.26001519587677318785587544488e-2)];
    pub(super) const A2: [(usize, f64); 2] = [
        (0, 1.97250569845378994544595329183e-2),
        (1, 5.91751709536136983633785987549e-2),
    ];
    pub(super) const A3: [(usize, f64); 2] = [
        (0, 2.95875854768068491816892993775e-2),
        (2, 8.87627564304205475450678981324e-2),
    ];
    pub(super) const A4: [(usize, f64); 3] = [
        (0, 2.41365134159266685502369798665e-1),
        (2, -8.84549479328286085344864962717e-1),
        (3, 9.24834003261792003115737966543e-1),
    ];
    pub(super) const A5: [(usize, f64); 3] = [
        (0, 3.7037037037037037037037037037e-2),
        (3, 1.70828608729473871279604482173e-1),
        (4, 1.25467687566822425016691814123e-1),
    ];
    pub(super) const A6: [(usize, f64); 4] = [
        (0, 3.7109375e-2),
        (3, 1.70252211019544039314978060272e-1),
        (4, 6.02165389804559606850219397283e-2),
        (5, -1.7578125e-2),
    ];
    pub(super) const A7: [(usize, f64); 5] = [
        (0, 3.70920001185047927108779319836e-2),
        (3, 1.70383925712239993810214054705e-1),
        (4, 1.07262030446373284651809199168e-1),
        (5, -1.53194377486244017527936158236e-2),
        (6, 8.27378916381402288758473766002e-3),
    ];
    pub(super) const A8: [(usize, f64); 6] = [
        (0, 6.24110958716075717114429577812e-1),
        (3, -3.36089262944694129406857109825),
        (4, -8.68219346841726006818189891453e-1),
        (5, 2.75920996994467083049415600797e1),
        (6, 2.01540675504778934086186788979e1),
        (7, -4.34898841810699588477366255144e1),
    ];
    pub(super) const A9: [(usize, f64); 7] = [
        (0, 4.77662536438264365890433908527e-1),
        (3, -2.48811461997166764192642586468),
        (4, -5.90290826836842996371446475743e-1),
        (5, 2.12300514481811942347288949897e1),
        (6, 1.52792336328824235832596922938e1),
        (7, -3.32882109689848629194453265587e1),
        (8, -2.03312017085086261358222928593e-2),
    ];
    pub(super) const A10: [(usize, f64); 8] = [
        (0, -9.3714243008598732571704021658e-1),
        (3, 5.18637242884406370830023853209),
        (4, 1.09143734899672957818500254654),
        (5, -8.14978701074692612513997267357),
        (6, -1.85200656599969598641566180701e1),
        (7, 2.27394870993505042818970056734e1),
        (8, 2.49360555267965238987089396762),
        (9, -3.0467644718982195003823669022),
    ];
    pub(super) const A11: [(usize, f64); 9] = [
        (0, 2.27331014751653820792359768449),
        (3, -1.05344954667372501984066689879e1),
        (4, -2.00087205822486249909675718444),
        (5, -1.79589318631187989172765950534e1),
        (6, 2.79488845294199600508499808837e1),
        (7, -2.85899827713502369474065508674),
        (8, -8.87285693353062954433549289258),
        (9, 1.23605671757943030647266201528e1),
        (10, 6.43392746015763530355970484046e-1),
    ];
    /// Weights of the 8th-order solution (SciPy's `A[12]`).
    pub(super) const B: [(usize, f64); 8] = [
        (0, 5.42937341165687622380535766363e-2),
        (5, 4.45031289275240888144113950566),
        (6, 1.89151789931450038304281599044),
        (7, -5.8012039600105847814672114227),
        (8, 3.1116436695781989440891606237e-1),
        (9, -1.52160949662516078556178806805e-1),
        (10, 2.01365400804030348374776537501e-1),
        (11, 4.47106157277725905176885569043e-2),
    ];
    /// `B − E3` (the 3rd-order weights): `err3 = Σ B k − Σ BHH k`.
    pub(super) const BHH: [(usize, f64); 3] = [
        (0, 0.244094488188976377952755905512),
        (8, 0.733846688281611857341361741547),
        (11, 0.220588235294117647058823529412e-1),
    ];
    /// 5th-order error estimator weights.
    pub(super) const E5: [(usize, f64); 8] = [
        (0, 0.1312004499419488073250102996e-1),
        (5, -0.1225156446376204440720569753e1),
        (6, -0.4957589496572501915214079952),
        (7, 0.1664377182454986536961530415e1),
        (8, -0.3503288487499736816886487290),
        (9, 0.3341791187130174790297318841),
        (10, 0.8192320648511571246570742613e-1),
        (11, -0.2235530786388629525884427845e-1),
    ];
    pub(super) const A13: [(usize, f64); 8] = [
        (0, 5.61675022830479523392909219681e-2),
        (6, 2.53500210216624811088794765333e-1),
        (7, -2.46239037470802489917441475441e-1),
        (8, -1.24191423263816360469010140626e-1),
        (9, 1.5329179827876569731206322685e-1),
        (10, 8.20105229563468988491666602057e-3),
        (11, 7.56789766054569976138603589584e-3),
        (12, -8.298e-3),
    ];
    pub(super) const A14: [(usize, f64); 8] = [
        (0, 3.18346481635021405060768473261e-2),
        (5, 2.83009096723667755288322961402e-2),
        (6, 5.35419883074385676223797384372e-2),
        (7, -5.49237485713909884646569340306e-2),
        (10, -1.08347328697249322858509316994e-4),
        (11, 3.82571090835658412954920192323e-4),
        (12, -3.40465008687404560802977114492e-4),
        (13, 1.41312443674632500278074618366e-1),
    ];
    pub(super) const A15: [(usize, f64); 8] = [
        (0, -4.28896301583791923408573538692e-1),
        (5, -4.69762141536116384314449447206),
        (6, 7.68342119606259904184240953878),
        (7, 4.06898981839711007970213554331),
        (8, 3.56727187455281109270669543021e-1),
        (12, -1.39902416515901462129418009734e-3),
        (13, 2.9475147891527723389556272149),
        (14, -9.15095847217987001081870187138),
    ];
    /// Dense-output coefficients for the 4th..7th interpolant terms.
    pub(super) const D: [[(usize, f64); 12]; 4] = [
        [
            (0, -0.84289382761090128651353491142e1),
            (5, 0.56671495351937776962531783590),
            (6, -0.30689499459498916912797304727e1),
            (7, 0.23846676565120698287728149680e1),
            (8, 0.21170345824450282767155149946e1),
            (9, -0.87139158377797299206789907490),
            (10, 0.22404374302607882758541771650e1),
            (11, 0.63157877876946881815570249290),
            (12, -0.88990336451333310820698117400e-1),
            (13, 0.18148505520854727256656404962e2),
            (14, -0.91946323924783554000451984436e1),
            (15, -0.44360363875948939664310572000e1),
        ],
        [
            (0, 0.10427508642579134603413151009e2),
            (5, 0.24228349177525818288430175319e3),
            (6, 0.16520045171727028198505394887e3),
            (7, -0.37454675472269020279518312152e3),
            (8, -0.22113666853125306036270938578e2),
            (9, 0.77334326684722638389603898808e1),
            (10, -0.30674084731089398182061213626e2),
            (11, -0.93321305264302278729567221706e1),
            (12, 0.15697238121770843886131091075e2),
            (13, -0.31139403219565177677282850411e2),
            (14, -0.93529243588444783865713862664e1),
            (15, 0.35816841486394083752465898540e2),
        ],
        [
            (0, 0.19985053242002433820987653617e2),
            (5, -0.38703730874935176555105901742e3),
            (6, -0.18917813819516756882830838328e3),
            (7, 0.52780815920542364900561016686e3),
            (8, -0.11573902539959630126141871134e2),
            (9, 0.68812326946963000169666922661e1),
            (10, -0.10006050966910838403183860980e1),
            (11, 0.77771377980534432092869265740),
            (12, -0.27782057523535084065932004339e1),
            (13, -0.60196695231264120758267380846e2),
            (14, 0.84320405506677161018159903784e2),
            (15, 0.11992291136182789328035130030e2),
        ],
        [
            (0, -0.25693933462703749003312586129e2),
            (5, -0.15418974869023643374053993627e3),
            (6, -0.23152937917604549567536039109e3),
            (7, 0.35763911791061412378285349910e3),
            (8, 0.93405324183624310003907691704e2),
            (9, -0.37458323136451633156875139351e2),
            (10, 0.10409964950896230045147246184e3),
            (11, 0.29840293426660503123344363579e2),
            (12, -0.43533456590011143754432175058e2),
            (13, 0.96324553959188282948394950600e2),
            (14, -0.39177261675615439165231486172e2),
            (15, -0.14972683625798562581422125276e3),
        ],
    ];
}

use tableau::*;

/// Unit roundoff as in `dop853.f` (`UROUND = 2.3D-16`).
const UROUND: f64 = 2.3e-16;
/// Safety factor of the step-size controller (`dop853.f` default).
const SAFE: f64 = 0.9;
/// Smallest allowed ratio `h_new / h` (`FAC1` in `dop853.f`).
const FAC_MIN: f64 = 0.333;
/// Largest allowed ratio `h_new / h` (`FAC2` in `dop853.f`).
const FAC_MAX: f64 = 6.0;
/// Exponent of the controller, `1/8` (`EXPO1` with `β = 0`).
const EXPO: f64 = 1.0 / 8.0;
/// Exponent of the previous error in the PI step-size controller (dop853.f uses 0; a
/// small β = 0.05 halves the rejections of the walker's knee-swing phases for ~7 % fewer
/// right-hand-side evaluations, measured on a 50-step controlled walk).
const BETA: f64 = 0.05;
/// Consecutive non-finite step attempts tolerated before [`IntegrateError::NonFinite`].
const MAX_NONFINITE: usize = 64;
/// Iteration bound of the root finder (Brent needs ~10–60 in practice).
const ROOT_MAX_ITER: usize = 200;
/// Iteration bound of the grazing minimiser.
const MIN_MAX_ITER: usize = 100;
/// Bound on real steps used to move an event onto the far side.
const MAX_PUSH: usize = 16;
/// Interior sampling points (fractions of the step) for grazing guards: eight evenly
/// spaced ones plus one close to each end, so extrema near the ends are bracketed too.
const THETAS: [f64; 10] = [
    1.0 / 64.0,
    1.0 / 9.0,
    2.0 / 9.0,
    3.0 / 9.0,
    4.0 / 9.0,
    5.0 / 9.0,
    6.0 / 9.0,
    7.0 / 9.0,
    8.0 / 9.0,
    63.0 / 64.0,
];
/// The 6-point Gauss–Legendre rule on [−1, 1] (exact for polynomials of degree 11):
/// nodes ±x with weight w.
const GAUSS_LEGENDRE_6: [(f64, f64); 3] = [
    (0.238_619_186_083_196_9, 0.467_913_934_572_691_05),
    (0.661_209_386_466_264_5, 0.360_761_573_048_138_6),
    (0.932_469_514_203_152, 0.171_324_492_379_170_35),
];
/// Number of samples per step including both ends.
const NS: usize = THETAS.len() + 2;
/// Most interior samples of a step's grazing screen at a finite
/// [`Tolerances::graze_resolution`] (the step size is capped so that they suffice).
const FINE_MAX: usize = 126;
/// Capacity of the sample grid.
const NS_MAX: usize = FINE_MAX + 2;
/// Guard values at the stage states of one step, by stage index (rows 0 and 12, the
/// step's ends, hold the exact guard values there).
type StageSamples = [[f64; MAX_GUARDS]; 13];
/// The stages in the order of their nodes `c_i` (stage 11, at `c = 1` but not on the
/// solution, is left out; row 12 is the step's end): 0, 0.053, 0.079, 0.118, 0.25,
/// 0.28, 0.31, 0.33, 0.6, 0.65, 0.86, 1.
const STAGE_ORDER: [usize; NS] = [0, 1, 2, 3, 6, 4, 7, 5, 9, 8, 10, 12];
/// The nodes of [`STAGE_ORDER`] (ascending; the last is the step's end).
const STAGE_NODES: [f64; NS] = {
    let mut nodes = [0.0; NS];
    let mut j = 0;
    while j < NS {
        let r = STAGE_ORDER[j];
        nodes[j] = if r == 12 { 1.0 } else { C[r] };
        j += 1;
    }
    nodes
};

/// `y + h·Σ a_j k_j` over the sparse row `row` (sum first, as in `dop853.f`; the loop
/// order keeps the contiguous state index innermost so it vectorises).
#[inline(always)]
fn stage_state<const N: usize, const M: usize>(
    y: &[f64; N],
    h: f64,
    k: &[[f64; N]; 16],
    row: &[(usize, f64); M],
) -> [f64; N] {
    let mut s = [0.0; N];
    for &(j, a) in row {
        for (si, kj) in s.iter_mut().zip(&k[j]) {
            *si += a * kj;
        }
    }
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = y[i] + h * s[i];
    }
    out
}

/// `Σ a_j k_j` over the sparse row `row`, for all components.
#[inline(always)]
fn row_sums<const N: usize, const M: usize>(
    k: &[[f64; N]; 16],
    row: &[(usize, f64); M],
) -> [f64; N] {
    let mut s = [0.0; N];
    for &(j, a) in row {
        for (si, kj) in s.iter_mut().zip(&k[j]) {
            *si += a * kj;
        }
    }
    s
}

fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// One DOP853 step of size `h` from `(t, y)`; `k[0]` must hold `f(t, y)`. Fills stages
/// `k[1..12]` and returns the 8th-order solution and the DOP853 error norm (NaN if any
/// stage or the solution is not finite).
#[inline]
fn rk_step<S: HybridOde<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; 16],
    tol: &Tolerances,
    stats: &mut Stats,
) -> ([f64; N], f64) {
    let stage = |i: usize, ts: f64, ys: &[f64; N], k: &mut [[f64; N]; 16]| {
        sys.rhs(ts, ys, &mut k[i]);
    };
    rk_step_with(y, t, h, k, tol, stats, sys.error_components(), stage)
}

/// [`rk_step`], also asking the system for its stage-sampled guards at the stage states
/// 1–10 (into `samples[i]` for stage `i`, see [`HybridOde::rhs_sampled`]).
#[inline]
#[allow(clippy::too_many_arguments)] // rk_step's arguments plus the sample rows
fn rk_step_sampled<S: HybridOde<N>, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    h: f64,
    k: &mut [[f64; N]; 16],
    tol: &Tolerances,
    stats: &mut Stats,
    samples: &mut StageSamples,
) -> ([f64; N], f64) {
    // Stage 11 sits at c = 1 off the solution; the screen uses the step's end there
    // (see `STAGE_ORDER`), so its guards are not asked for.
    let stage = |i: usize, ts: f64, ys: &[f64; N], k: &mut [[f64; N]; 16]| {
        if i == 11 {
            sys.rhs(ts, ys, &mut k[i]);
        } else {
            sys.rhs_sampled(ts, ys, &mut k[i], &mut samples[i]);
        }
    };
    rk_step_with(y, t, h, k, tol, stats, sys.error_components(), stage)
}

/// The DOP853 step of [`rk_step`] with the stage evaluation `stage(i, t_i, y_i, k)`
/// (which fills `k[i]`) supplied by the caller; `error_components` as
/// [`HybridOde::error_components`].
#[inline(always)]
#[allow(clippy::too_many_arguments)] // rk_step's arguments plus the stage evaluation
fn rk_step_with<F, const N: usize>(
    y: &[f64; N],
    t: f64,
    h: f64,
    k: &mut [[f64; N]; 16],
    tol: &Tolerances,
    stats: &mut Stats,
    error_components: usize,
    mut stage: F,
) -> ([f64; N], f64)
where
    F: FnMut(usize, f64, &[f64; N], &mut [[f64; N]; 16]),
{
    let ys = stage_state(y, h, k, &A1);
    stage(1, t + C[1] * h, &ys, k);
    let ys = stage_state(y, h, k, &A2);
    stage(2, t + C[2] * h, &ys, k);
    let ys = stage_state(y, h, k, &A3);
    stage(3, t + C[3] * h, &ys, k);
    let ys = stage_state(y, h, k, &A4);
    stage(4, t + C[4] * h, &ys, k);
    let ys = stage_state(y, h, k, &A5);
    stage(5, t + C[5] * h, &ys, k);
    let ys = stage_state(y, h, k, &A6);
    stage(6, t + C[6] * h, &ys, k);
    let ys = stage_state(y, h, k, &A7);
    stage(7, t + C[7] * h, &ys, k);
    let ys = stage_state(y, h, k, &A8);
    stage(8, t + C[8] * h, &ys, k);
    let ys = stage_state(y, h, k, &A9);
    stage(9, t + C[9] * h, &ys, k);
    let ys = stage_state(y, h, k, &A10);
    stage(10, t + C[10] * h, &ys, k);
    let ys = stage_state(y, h, k, &A11);
    stage(11, t + h, &ys, k);
    stats.rhs_evals += 11;

    let sb = row_sums(k, &B);
    let sbhh = row_sums(k, &BHH);
    let se5 = row_sums(k, &E5);
    let mut y_new = [0.0; N];
    let mut err5 = 0.0;
    let mut err3 = 0.0;
    let n_err = error_components.clamp(1, N);
    for i in 0..N {
        y_new[i] = y[i] + h * sb[i];
        if i >= n_err {
            continue;
        }
        let sk = tol.atol + tol.rtol * y[i].abs().max(y_new[i].abs());
        let e3 = (sb[i] - sbhh[i]) / sk;
        let e5 = se5[i] / sk;
        err3 += e3 * e3;
        err5 += e5 * e5;
    }
    let finite = all_finite(&y_new) && k[1..12].iter().all(all_finite);
    if !finite {
        return (y_new, f64::NAN);
    }
    let err = if err5 == 0.0 && err3 == 0.0 {
        0.0
    } else {
        h.abs() * err5 / (n_err as f64 * (err5 + 0.01 * err3)).sqrt()
    };
    (y_new, err)
}

/// Dense output of one accepted step: DOP853's 7th-order continuous extension.
///
/// Valid on `[t_start(), t_end()]`; evaluating outside extrapolates the polynomial.
/// When the step ended on an event, `t_end()` is the event time (the polynomial still
/// spans the whole accepted step).
#[derive(Clone, Debug)]
pub struct DenseStep<const N: usize> {
    t_a: f64,
    t_b: f64,
    h: f64,
    y_a: [f64; N],
    f: [[f64; N]; 7],
}

impl<const N: usize> DenseStep<N> {
    /// Start of the interval covered.
    pub fn t_start(&self) -> f64 {
        self.t_a
    }

    /// End of the interval covered (the step end, or the event time).
    pub fn t_end(&self) -> f64 {
        self.t_b
    }

    /// Length of the underlying accepted step (`≥ t_end() − t_start()`).
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Interpolated state at `t`.
    pub fn eval(&self, t: f64) -> [f64; N] {
        let mut out = [0.0; N];
        self.eval_into(t, &mut out);
        out
    }

    /// Interpolated state at `t`, written into `out`.
    pub fn eval_into(&self, t: f64, out: &mut [f64; N]) {
        let x = (t - self.t_a) / self.h;
        let x1 = 1.0 - x;
        for (i, o) in out.iter_mut().enumerate() {
            let f = |r: usize| self.f[r][i];
            *o = self.y_a[i]
                + x * (f(0)
                    + x1 * (f(1) + x * (f(2) + x1 * (f(3) + x * (f(4) + x1 * (f(5) + x * f(6)))))));
        }
    }

    /// Interpolated component `i` at `t`.
    pub fn eval_component(&self, i: usize, t: f64) -> f64 {
        let x = (t - self.t_a) / self.h;
        let x1 = 1.0 - x;
        let f = |r: usize| self.f[r][i];
        self.y_a[i]
            + x * (f(0)
                + x1 * (f(1) + x * (f(2) + x1 * (f(3) + x * (f(4) + x1 * (f(5) + x * f(6)))))))
    }

    /// Build from an accepted step; `k[0]` = `f(t, y)`, `k[1..12]` the stages and
    /// `k[12]` = `f(t + h, y_new)`. Computes the three extra stages into `k[13..16]`.
    /// Returns `None` if they are not finite.
    fn build<S: HybridOde<N>>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        y_new: &[f64; N],
        h: f64,
        k: &mut [[f64; N]; 16],
        stats: &mut Stats,
    ) -> Option<Self> {
        let ys = stage_state(y, h, k, &A13);
        sys.rhs(t + C[13] * h, &ys, &mut k[13]);
        let ys = stage_state(y, h, k, &A14);
        sys.rhs(t + C[14] * h, &ys, &mut k[14]);
        let ys = stage_state(y, h, k, &A15);
        sys.rhs(t + C[15] * h, &ys, &mut k[15]);
        stats.rhs_evals += 3;
        stats.dense_outputs += 1;
        if !k[13..16].iter().all(all_finite) {
            return None;
        }
        let mut f = [[0.0; N]; 7];
        for i in 0..N {
            let dy = y_new[i] - y[i];
            f[0][i] = dy;
            f[1][i] = h * k[0][i] - dy;
            f[2][i] = 2.0 * dy - h * (k[12][i] + k[0][i]);
        }
        for (r, d) in D.iter().enumerate() {
            let s = row_sums(k, d);
            for i in 0..N {
                f[3 + r][i] = h * s[i];
            }
        }
        Some(Self {
            t_a: t,
            t_b: t + h,
            h,
            y_a: *y,
            f,
        })
    }
}

/// The free cubic Hermite interpolant of a step (the first three dense-output terms),
/// used to pre-screen grazing guards without the three extra stages.
struct Hermite<const N: usize> {
    t_a: f64,
    h: f64,
    y_a: [f64; N],
    f: [[f64; N]; 3],
}

impl<const N: usize> Hermite<N> {
    fn new(t: f64, y: &[f64; N], y_new: &[f64; N], h: f64, f_a: &[f64; N], f_b: &[f64; N]) -> Self {
        let mut f = [[0.0; N]; 3];
        for i in 0..N {
            let dy = y_new[i] - y[i];
            f[0][i] = dy;
            f[1][i] = h * f_a[i] - dy;
            f[2][i] = 2.0 * dy - h * (f_b[i] + f_a[i]);
        }
        Self {
            t_a: t,
            h,
            y_a: *y,
            f,
        }
    }

    /// The box and the rate bounds of the interpolant over its step (see
    /// [`StepRegion`]). Its derivative `p'(x)/h` is a quadratic in `x = (t − t_a)/h`
    /// (`p(x) = y_a + c₁x + c₂x² + c₃x³`, `p'(0) = h·f_a`, `p'(1) = h·f_b`); its largest
    /// magnitude is at an end or at the vertex. The values stay within the two cones
    /// from the ends, `|y(t) − y(t_end)| ≤ rate·|t − t_end|`. Both are widened by a
    /// relative 1e-9 for the rounding of this arithmetic against the samples'.
    fn region(&self, y_b: &[f64; N]) -> StepRegion<N> {
        let mut r = StepRegion {
            t_a: self.t_a,
            t_b: self.t_a + self.h,
            y_lo: [0.0; N],
            y_hi: [0.0; N],
            rate: [0.0; N],
        };
        for (k, &yb) in y_b.iter().enumerate() {
            let (c1, c2, c3) = (
                self.f[0][k] + self.f[1][k],
                self.f[2][k] - self.f[1][k],
                -self.f[2][k],
            );
            let d = |x: f64| c1 + x * (2.0 * c2 + x * 3.0 * c3);
            let mut m = d(0.0).abs().max(d(1.0).abs());
            if c3 != 0.0 {
                let xv = -c2 / (3.0 * c3);
                if xv > 0.0 && xv < 1.0 {
                    m = m.max(d(xv).abs());
                }
            }
            let rate = m / self.h * (1.0 + 1e-9);
            let spread = 0.5 * rate * self.h;
            let (lo, hi) = (self.y_a[k].min(yb), self.y_a[k].max(yb));
            r.rate[k] = rate;
            r.y_lo[k] = lo - spread - 1e-9 * lo.abs();
            r.y_hi[k] = hi + spread + 1e-9 * hi.abs();
        }
        r
    }

    fn eval(&self, t: f64) -> [f64; N] {
        let x = (t - self.t_a) / self.h;
        let x1 = 1.0 - x;
        let mut out = [0.0; N];
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.y_a[i] + x * (self.f[0][i] + x1 * (self.f[1][i] + x * self.f[2][i]));
        }
        out
    }
}

/// Evaluates single normalised guards `s·g_i(t, y_dense(t))` on a dense step.
struct Probe<'a, S, const N: usize> {
    sys: &'a S,
    dense: &'a DenseStep<N>,
    ng: usize,
    buf: [f64; MAX_GUARDS],
    evals: u64,
}

impl<'a, S: HybridOde<N>, const N: usize> Probe<'a, S, N> {
    fn new(sys: &'a S, dense: &'a DenseStep<N>, ng: usize) -> Self {
        Self {
            sys,
            dense,
            ng,
            buf: [0.0; MAX_GUARDS],
            evals: 0,
        }
    }

    /// All guards at `t` on the interpolant (into `self.buf`).
    fn all(&mut self, t: f64) -> &[f64; MAX_GUARDS] {
        let y = self.dense.eval(t);
        self.sys.guards(t, &y, &mut self.buf[..self.ng]);
        self.evals += 1;
        &self.buf
    }

    fn phi(&mut self, i: usize, s: f64, t: f64) -> f64 {
        let y = self.dense.eval(t);
        self.evals += 1;
        s * self.sys.guard(i, t, &y)
    }
}

/// Crossing of a guard between two consecutive values, in normalised form.
/// Returns the sign `s` (`+1` falling, `-1` rising) if the pair shows one.
fn pair_crossing(dir: Direction, ga: f64, gb: f64) -> Option<f64> {
    if dir.allows_falling() && ga > 0.0 && gb <= 0.0 {
        Some(1.0)
    } else if dir.allows_rising() && ga < 0.0 && gb >= 0.0 {
        Some(-1.0)
    } else {
        None
    }
}

/// Senses to examine for a direction: `+1` (falling) and/or `-1` (rising).
fn senses(dir: Direction) -> impl Iterator<Item = f64> {
    let f = dir.allows_falling().then_some(1.0);
    let r = dir.allows_rising().then_some(-1.0);
    f.into_iter().chain(r)
}

/// The set bits of `mask`, lowest first.
fn bits(mask: u64) -> impl Iterator<Item = usize> {
    let mut rest = mask;
    std::iter::from_fn(move || {
        (rest != 0).then(|| {
            let i = rest.trailing_zeros() as usize;
            rest &= rest - 1;
            i
        })
    })
}

fn check_guards(ng: usize, t: f64, g: &[f64; MAX_GUARDS]) -> Result<(), IntegrateError> {
    match g[..ng].iter().position(|v| !v.is_finite()) {
        Some(index) => Err(IntegrateError::NonFiniteGuard { t, index }),
        None => Ok(()),
    }
}

/// How the state at a located event is produced.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum EventState {
    /// A real DOP853 step from the start of the accepted step to the event time (and a
    /// few more, bounded, to push the fired guards onto their far side): the event state
    /// carries the method's 8th-order accuracy, at 11 right-hand-side evaluations per
    /// step taken.
    #[default]
    Restep,
    /// The dense output (7th order) at the event time, pushed along the interpolant:
    /// no extra right-hand-side evaluations. The guards are located on the same
    /// interpolant, so they are as exact at the event as with [`EventState::Restep`];
    /// the state itself carries the interpolation error (of the order of the
    /// tolerances).
    Interpolant,
}

/// Hand-written DOP853 (Dormand–Prince 8(5,3)) integrator with dense output and
/// directed event location. See the [module documentation](super) for the algorithm.
///
/// Holds the tolerances, the step size proposed after the last accepted step (reused by
/// the next call as a warm start) and cumulative [`Stats`].
#[derive(Clone, Debug)]
pub struct Dop853<const N: usize> {
    tol: Tolerances,
    h_next: Option<f64>,
    /// Error norm of the last accepted step (for the PI step-size controller).
    err_old: f64,
    stats: Stats,
    event_state: EventState,
    /// Buffers of the event loop (one allocation per integrator, none per call).
    scratch: Box<Scratch<N>>,
}

impl<const N: usize> Dop853<N> {
    /// A new integrator; fails if the tolerances do not pass [`Tolerances::validate`].
    pub fn new(tol: Tolerances) -> Result<Self, IntegrateError> {
        tol.validate()?;
        Ok(Self {
            tol,
            h_next: None,
            err_old: 1e-4,
            stats: Stats::default(),
            event_state: EventState::Restep,
            scratch: Scratch::new(),
        })
    }

    /// The same integrator producing event states as `event_state` says.
    pub fn with_event_state(mut self, event_state: EventState) -> Self {
        self.event_state = event_state;
        self
    }

    /// How event states are produced.
    pub fn event_state_mode(&self) -> EventState {
        self.event_state
    }

    /// The tolerances in use.
    pub fn tolerances(&self) -> &Tolerances {
        &self.tol
    }

    /// Cumulative statistics since construction or the last [`Dop853::reset_stats`].
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Zero the statistics.
    pub fn reset_stats(&mut self) {
        self.stats = Stats::default();
    }

    /// Forget the warm-start step size, so the next call estimates a fresh initial step
    /// with Hairer's heuristic (useful after a discontinuity such as an impact).
    pub fn reset_step_size(&mut self) {
        self.h_next = None;
    }

    /// The step size the next call will try first (`None`: it will estimate one).
    pub fn next_step_size(&self) -> Option<f64> {
        self.h_next
    }

    /// Integrate from `(t0, y0)` until the first located guard crossing or `t_end`.
    pub fn advance<S: HybridOde<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
    ) -> Result<SegmentEnd<N>, IntegrateError> {
        self.run(sys, t0, y0, t_end, None::<&mut fn(&DenseStep<N>)>)
    }

    /// Same as [`Dop853::advance`], calling `observer` after every accepted step with the
    /// step's dense interpolant, which covers `[t_a, min(t_b, t_event)]` (so a recorder
    /// can sample the trajectory at fixed times). Costs three extra rhs evaluations per
    /// step.
    pub fn advance_observed<S: HybridOde<N>, O: FnMut(&DenseStep<N>)>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        mut observer: O,
    ) -> Result<SegmentEnd<N>, IntegrateError> {
        self.run(sys, t0, y0, t_end, Some(&mut observer))
    }

    /// Integrate with `steps` equal DOP853 steps and no error control, guards or dense
    /// output (for checking the order of the method). Does not touch the warm start.
    pub fn advance_fixed<S: HybridOde<N>>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        steps: usize,
    ) -> Result<[f64; N], IntegrateError> {
        if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) || steps == 0 {
            return Err(IntegrateError::InvalidTimeSpan { t0, t_end });
        }
        let h = (t_end - t0) / steps as f64;
        let mut k = [[0.0; N]; 16];
        let mut y = *y0;
        for n in 0..steps {
            let t = t0 + n as f64 * h;
            sys.rhs(t, &y, &mut k[0]);
            self.stats.rhs_evals += 1;
            let (y_new, err) = rk_step(sys, t, &y, h, &mut k, &self.tol, &mut self.stats);
            if !err.is_finite() || !all_finite(&k[0]) {
                return Err(IntegrateError::NonFinite { t });
            }
            y = y_new;
            self.stats.accepted_steps += 1;
        }
        Ok(y)
    }

    fn run<S: HybridOde<N>, O: FnMut(&DenseStep<N>)>(
        &mut self,
        sys: &S,
        t0: f64,
        y0: &[f64; N],
        t_end: f64,
        mut observer: Option<&mut O>,
    ) -> Result<SegmentEnd<N>, IntegrateError> {
        let ng = check_call(sys, t0, y0, t_end)?;
        if t_end == t0 {
            return Ok(reached_end(t0, *y0));
        }
        let tol = self.tol;
        let mut pass = Pass::new(
            sys,
            ng,
            tol,
            self.event_state,
            &mut self.stats,
            &mut self.scratch,
        );
        pass.start(t0, y0)?;
        let mut h = match self.h_next {
            Some(h) => h,
            None => {
                let f0 = pass.w.k[0];
                hinit(sys, &tol, pass.stats, t0, y0, &f0)
            }
        };
        let mut control = StepControl {
            err_old: self.err_old,
            reject: false,
            nonfinite: 0,
        };
        let (mut t, mut y) = (t0, *y0);
        for _ in 0..tol.max_steps {
            let mut h_proposed = h.min(tol.h_max);
            if pass.graze_mask != 0 && tol.graze_resolution.is_finite() {
                // The finest grazing grid has FINE_MAX interior samples.
                h_proposed = h_proposed.min((FINE_MAX + 1) as f64 * tol.graze_resolution);
            }
            let last = t + 1.01 * h_proposed >= t_end;
            h = clip_step(&tol, t, h_proposed, last.then_some(t_end))?;
            let (y_new, err) = match pass.attempt(&mut control, t, &y, h)? {
                Attempt::Accepted { y_new, err } => (y_new, err),
                Attempt::Rejected { h_retry } => {
                    h = h_retry;
                    continue;
                }
            };

            // ---- accepted step [t, t_new] ----
            pass.stats.accepted_steps += 1;
            let t_new = if last { t_end } else { t + h };
            let h_new = control.next_step_size(err, h, last.then_some(h_proposed), tol.h_max);
            self.h_next = Some(h_new);
            self.err_old = control.err_old;
            pass.guards_at_end(t_new, &y_new)?;
            let step = AcceptedStep {
                t,
                y: &y,
                t_new,
                y_new: &y_new,
                h,
            };
            let (cand, dense) = pass.crossings(&step, observer.is_some())?;
            if cand == 0 {
                // No crossing: hand the step to the observer and move on.
                if let (Some(obs), Some(d)) = (observer.as_mut(), dense.as_ref()) {
                    obs(d);
                }
                t = t_new;
                y = y_new;
                pass.advance_start();
                h = h_new;
                if last {
                    return Ok(reached_end(t_end, y));
                }
                continue;
            }
            // A crossing was found, so the dense output was built.
            let Some(dense) = dense else {
                return Err(IntegrateError::NonFinite { t });
            };
            return Ok(pass.finish_on_event(&step, dense, cand, observer));
        }
        Err(IntegrateError::TooManySteps {
            t,
            steps: tol.max_steps,
        })
    }
}

/// The step size to try from `t`: `h`, or the rest of the interval when the step is the
/// `last` one (`Some(t_end)`); a collapsed step size is an error.
fn clip_step(tol: &Tolerances, t: f64, h: f64, last: Option<f64>) -> Result<f64, IntegrateError> {
    match last {
        Some(t_end) => Ok(t_end - t),
        None if h < tol.h_min || 0.1 * h <= t.abs() * UROUND => {
            Err(IntegrateError::StepSizeCollapse { t, h })
        }
        None => Ok(h),
    }
}

/// The samples of guard `i` in normalised form `s·g_i` (far side ≤ 0).
fn normalised<'p>(
    samples: &[[f64; MAX_GUARDS]],
    i: usize,
    s: f64,
    phis: &'p mut [f64; NS_MAX],
) -> &'p [f64] {
    for (phi, row) in phis.iter_mut().zip(samples) {
        *phi = s * row[i];
    }
    &phis[..samples.len()]
}

/// Whether a guard with the values `g_a`, `g_b` at a step's ends and a rate bound times
/// the step size `lh` cannot fire inside the step in any sense its direction allows:
/// for each sense `s`, `s·g` stays strictly positive (its lower bound, where the cones
/// `s·g_a − L(t − t_a)` and `s·g_b − L(t_b − t)` meet, `(s·g_a + s·g_b − L·h)/2`, is
/// positive) or never leaves `≤ 0` (the upper bound `(s·g_a + s·g_b + L·h)/2` is not
/// positive). `lh` is widened by a relative 1e-6 against rounding.
fn proven_one_sided(direction: Direction, g_a: f64, g_b: f64, lh: f64) -> bool {
    if !lh.is_finite() {
        return false;
    }
    let lh = lh * (1.0 + 1e-6);
    senses(direction).all(|s| {
        let (a, b) = (s * g_a, s * g_b);
        (a > 0.0 && b > 0.0 && a + b > lh) || (a <= 0.0 && b <= 0.0 && a + b + lh <= 0.0)
    })
}

/// The uniform grid of `ts.len() − 1` intervals over the step `[t, t + h]`, ending
/// exactly at the step's end `t_b`.
fn fill_fine_grid(ts: &mut [f64], t: f64, h: f64, t_b: f64) {
    let intervals = ts.len() - 1;
    for (j, tj) in ts.iter_mut().enumerate() {
        *tj = t + h * (j as f64 / intervals as f64);
    }
    ts[0] = t;
    ts[intervals] = t_b;
}

/// The node of stage-sample row `r` (row 12 is the step's end).
fn stage_node(r: usize) -> f64 {
    if r == 12 { 1.0 } else { C[r] }
}

/// The widest gap between consecutive stage samples, as a fraction of the step (0.27).
fn stage_gap() -> f64 {
    STAGE_ORDER
        .windows(2)
        .map(|p| stage_node(p[1]) - stage_node(p[0]))
        .fold(0.0, f64::max)
}

/// [`stage_gap_at`] for a non-decreasing sequence of fractions: the gap holding the
/// previous fraction is where the search for the next one starts.
#[derive(Default)]
struct GapCursor {
    gap: usize,
}

impl GapCursor {
    /// The width of the first stage gap holding `th` (0 if none does); `th` must not be
    /// below the previous call's.
    fn width(&mut self, th: f64) -> f64 {
        // The gaps before `gap` end below an earlier fraction, so below `th`; the first
        // gap ending at or after `th` holds it unless `th` is below the first node.
        while self.gap < NS - 1 && th > STAGE_NODES[self.gap + 1] {
            self.gap += 1;
        }
        if self.gap < NS - 1 && th >= STAGE_NODES[self.gap] {
            STAGE_NODES[self.gap + 1] - STAGE_NODES[self.gap]
        } else {
            0.0
        }
    }
}

/// The width of the gap between consecutive stage samples that holds the fraction `th`
/// of the step (the definition [`GapCursor`] follows).
#[cfg(test)]
fn stage_gap_at(th: f64) -> f64 {
    STAGE_ORDER
        .windows(2)
        .find(|p| th >= stage_node(p[0]) && th <= stage_node(p[1]))
        .map_or(0.0, |p| stage_node(p[1]) - stage_node(p[0]))
}

/// A segment that reached `t_end` without a crossing.
fn reached_end<const N: usize>(t_end: f64, y: [f64; N]) -> SegmentEnd<N> {
    SegmentEnd {
        t: t_end,
        y,
        cause: StopCause::EndTime,
        fired: 0,
    }
}

/// Checks the arguments of a call; returns the number of guards.
fn check_call<S: HybridOde<N>, const N: usize>(
    sys: &S,
    t0: f64,
    y0: &[f64; N],
    t_end: f64,
) -> Result<usize, IntegrateError> {
    if !(t0.is_finite() && t_end.is_finite() && t_end >= t0) {
        return Err(IntegrateError::InvalidTimeSpan { t0, t_end });
    }
    if !all_finite(y0) {
        return Err(IntegrateError::NonFinite { t: t0 });
    }
    let ng = sys.num_guards();
    if ng > MAX_GUARDS {
        return Err(IntegrateError::TooManyGuards { count: ng });
    }
    Ok(ng)
}

/// Hairer's initial step-size heuristic (`HINIT` in `dop853.f`, order 8); `f0` is
/// `f(t, y)`.
fn hinit<S: HybridOde<N>, const N: usize>(
    sys: &S,
    tol: &Tolerances,
    stats: &mut Stats,
    t: f64,
    y: &[f64; N],
    f0: &[f64; N],
) -> f64 {
    let (atol, rtol, h_max) = (tol.atol, tol.rtol, tol.h_max);
    // Only the error-controlled components: a quadrature that starts at 0 with a
    // nonzero rate would otherwise make the first step absurdly small.
    let n_err = sys.error_components().clamp(1, N);
    let mut dnf = 0.0;
    let mut dny = 0.0;
    for i in 0..n_err {
        let sk = atol + rtol * y[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    // Explicit Euler step; shrink if it lands where f is not finite (bounded).
    let mut f1 = [0.0; N];
    let mut der2 = f64::NAN;
    for _ in 0..12 {
        let mut y1 = [0.0; N];
        for i in 0..N {
            y1[i] = y[i] + h * f0[i];
        }
        sys.rhs(t + h, &y1, &mut f1);
        stats.rhs_evals += 1;
        if all_finite(&f1) {
            let mut s = 0.0;
            for i in 0..n_err {
                let sk = atol + rtol * y[i].abs();
                s += ((f1[i] - f0[i]) / sk).powi(2);
            }
            der2 = s.sqrt() / h;
            break;
        }
        h *= 0.1;
    }
    if !der2.is_finite() {
        return h;
    }
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (1e-6f64).max(h * 1e-3)
    } else {
        (0.01 / der12).powf(1.0 / 8.0)
    };
    (100.0 * h).min(h1).min(h_max)
}

/// Step-size control state of one call: the PI controller's memory and the rejection
/// bookkeeping.
struct StepControl {
    /// Error norm of the last accepted step.
    err_old: f64,
    /// Whether the last attempt was rejected (the next accepted step may not grow).
    reject: bool,
    /// Consecutive attempts with non-finite values.
    nonfinite: usize,
}

impl StepControl {
    /// The step size after an accepted step of size `h` with error norm `err`
    /// (PI control, Gustafsson; Hairer's β: damps the step-size oscillation that
    /// otherwise rejects every few steps while a knee swings into its stop). `clipped`
    /// is the step size proposed before a last step was clipped to `t_end`. An accepted
    /// step also ends a run of non-finite attempts.
    fn next_step_size(&mut self, err: f64, h: f64, clipped: Option<f64>, h_max: f64) -> f64 {
        self.nonfinite = 0;
        let fac11 = err.powf(EXPO);
        let fac =
            (1.0 / FAC_MAX).max((1.0 / FAC_MIN).min(fac11 / (self.err_old.powf(BETA) * SAFE)));
        self.err_old = err.max(1e-4);
        let mut h_new = (h / fac).min(h_max);
        if self.reject {
            h_new = h_new.min(h);
        }
        self.reject = false;
        if let Some(h_proposed) = clipped {
            // A step clipped to t_end says little about the natural step size.
            h_new = h_new.max(h_proposed.min(h_max));
        }
        h_new
    }
}

/// Outcome of one step attempt.
enum Attempt<const N: usize> {
    /// Error within tolerance; `k[12]` holds the FSAL evaluation at the new point.
    Accepted { y_new: [f64; N], err: f64 },
    /// Try again with this step size.
    Rejected { h_retry: f64 },
}

/// An accepted step `[t, t_new]` (`t_new` is `t + h`, or `t_end` for a clipped last
/// step).
struct AcceptedStep<'a, const N: usize> {
    t: f64,
    y: &'a [f64; N],
    t_new: f64,
    y_new: &'a [f64; N],
    h: f64,
}

/// The earliest located crossing of an accepted step.
struct LocatedEvent {
    /// Its time t*.
    t_star: f64,
    /// The guard that causes the event.
    cause: usize,
    /// Guards crossing within [`SIMULTANEOUS_EVENT_WINDOW`] of t*.
    fired: u64,
    /// The event state may be pushed forward up to here (the fired guards' bracket
    /// ends).
    cap: f64,
}

/// Scratch buffers of the event loop, kept in the integrator so that a call does not
/// zero kilobytes of arrays (that was 5 % of a walking episode's instructions). Only
/// the entries a call writes are read back.
#[derive(Clone, Debug)]
struct Scratch<const N: usize> {
    /// Stages of the current step (see [`rk_step`]; `k[0]` = f at the step start).
    k: [[f64; N]; 16],
    /// Guards at the start and the end of the current step.
    g_a: [f64; MAX_GUARDS],
    g_b: [f64; MAX_GUARDS],
    specs: [GuardSpec; MAX_GUARDS],
    /// Sample times and guard values of the grazing search.
    ts: [f64; NS_MAX],
    samples: [[f64; MAX_GUARDS]; NS_MAX],
    /// Whether grid sample `j` evaluated every guard (the stage-sampled ones too).
    full: [bool; NS_MAX],
    /// Crossing brackets and senses, valid for the guards of the candidate mask.
    brackets: [Bracket; MAX_GUARDS],
    sense: [f64; MAX_GUARDS],
    /// Stage samples of the stage-sampled grazing guards, of the current attempt.
    stage: StageSamples,
}

impl<const N: usize> Scratch<N> {
    fn new() -> Box<Self> {
        Box::new(Self {
            k: [[0.0; N]; 16],
            g_a: [0.0; MAX_GUARDS],
            g_b: [0.0; MAX_GUARDS],
            specs: [GuardSpec::new(Direction::Either); MAX_GUARDS],
            ts: [0.0; NS_MAX],
            samples: [[0.0; MAX_GUARDS]; NS_MAX],
            full: [false; NS_MAX],
            brackets: [Bracket {
                lo: 0.0,
                phi_lo: 0.0,
                hi: 0.0,
                phi_hi: 0.0,
            }; MAX_GUARDS],
            sense: [0.0; MAX_GUARDS],
            stage: [[0.0; MAX_GUARDS]; 13],
        })
    }
}

/// One call of the event loop: the system, its guard layout, the integrator's
/// settings, statistics and scratch space.
struct Pass<'a, S, const N: usize> {
    sys: &'a S,
    ng: usize,
    /// Bit `i` set if guard `i` is grazing.
    graze_mask: u64,
    /// The grazing guards screened on stage samples ([`HybridOde::rhs_sampled`]).
    stage_mask: u64,
    /// Samples in the current step's grid, both ends included.
    ns: usize,
    tol: Tolerances,
    mode: EventState,
    stats: &'a mut Stats,
    w: &'a mut Scratch<N>,
}

impl<'a, S: HybridOde<N>, const N: usize> Pass<'a, S, N> {
    /// A pass over `sys` with `ng` guards; reads the guard layout.
    fn new(
        sys: &'a S,
        ng: usize,
        tol: Tolerances,
        mode: EventState,
        stats: &'a mut Stats,
        w: &'a mut Scratch<N>,
    ) -> Self {
        let mut graze_mask = 0u64;
        for (i, s) in w.specs.iter_mut().enumerate().take(ng) {
            *s = sys.guard_spec(i);
            if s.grazing {
                graze_mask |= 1 << i;
            }
        }
        let stage_mask = graze_mask & sys.stage_sampled_guards();
        Self {
            sys,
            ng,
            graze_mask,
            stage_mask,
            ns: NS,
            tol,
            mode,
            stats,
            w,
        }
    }

    /// Evaluates the guards and `f` at the start `(t0, y0)`.
    fn start(&mut self, t0: f64, y0: &[f64; N]) -> Result<(), IntegrateError> {
        let (sys, ng, w) = (self.sys, self.ng, &mut *self.w);
        if ng > 0 {
            sys.guards(t0, y0, &mut w.g_a[..ng]);
            self.stats.guard_evals += 1;
            check_guards(ng, t0, &w.g_a)?;
        }
        sys.rhs(t0, y0, &mut w.k[0]);
        self.stats.rhs_evals += 1;
        if !all_finite(&w.k[0]) {
            return Err(IntegrateError::NonFinite { t: t0 });
        }
        Ok(())
    }

    /// One step attempt of size `h` from `(t, y)`.
    fn attempt(
        &mut self,
        control: &mut StepControl,
        t: f64,
        y: &[f64; N],
        h: f64,
    ) -> Result<Attempt<N>, IntegrateError> {
        let (sys, w) = (self.sys, &mut *self.w);
        let (y_new, err) = if self.stage_mask != 0 {
            rk_step_sampled(sys, t, y, h, &mut w.k, &self.tol, self.stats, &mut w.stage)
        } else {
            rk_step(sys, t, y, h, &mut w.k, &self.tol, self.stats)
        };
        let mut finite = err.is_finite();
        let accept = finite && err <= 1.0;
        if accept {
            // FSAL evaluation at the new point.
            sys.rhs(t + h, &y_new, &mut w.k[12]);
            self.stats.rhs_evals += 1;
            finite = all_finite(&w.k[12]);
        }
        if !finite {
            control.nonfinite += 1;
            self.stats.rejected_steps += 1;
            let h_retry = h * FAC_MIN;
            control.reject = true;
            if control.nonfinite >= MAX_NONFINITE || h_retry < self.tol.h_min {
                return Err(IntegrateError::NonFinite { t });
            }
            return Ok(Attempt::Rejected { h_retry });
        }
        if !accept {
            self.stats.rejected_steps += 1;
            control.reject = true;
            let h_retry = h / (1.0 / FAC_MIN).min(err.powf(EXPO) / SAFE);
            return Ok(Attempt::Rejected { h_retry });
        }
        Ok(Attempt::Accepted { y_new, err })
    }

    /// Evaluates the guards at the end of an accepted step (into `g_b`).
    fn guards_at_end(&mut self, t_new: f64, y_new: &[f64; N]) -> Result<(), IntegrateError> {
        if self.ng > 0 {
            self.sys.guards(t_new, y_new, &mut self.w.g_b[..self.ng]);
            self.stats.guard_evals += 1;
            check_guards(self.ng, t_new, &self.w.g_b)?;
        }
        Ok(())
    }

    /// The end of the accepted step becomes the start of the next one.
    fn advance_start(&mut self) {
        let w = &mut *self.w;
        w.k[0] = w.k[12];
        w.g_a[..self.ng].copy_from_slice(&w.g_b[..self.ng]);
    }

    /// The guards that cross in an accepted step (endpoint sign changes and grazing
    /// dips; `brackets`/`sense` hold their brackets), and the step's dense output if a
    /// guard crossed, a grazing guard needed it or `observed`.
    fn crossings(
        &mut self,
        step: &AcceptedStep<'_, N>,
        observed: bool,
    ) -> Result<(u64, Option<DenseStep<N>>), IntegrateError> {
        let mut cand = self.endpoint_crossings(step);
        let flagged = self.screen_grazing(step, cand);
        let dense = if cand != 0 || flagged != 0 || observed {
            let w = &mut *self.w;
            let Some(mut d) = DenseStep::build(
                self.sys, step.t, step.y, step.y_new, step.h, &mut w.k, self.stats,
            ) else {
                return Err(IntegrateError::NonFinite { t: step.t });
            };
            d.t_b = step.t_new;
            Some(d)
        } else {
            None
        };
        if let (true, Some(dense)) = (flagged != 0, dense.as_ref()) {
            cand |= self.refine_grazing(flagged, dense);
        }
        Ok((cand, dense))
    }

    /// Phase A: guards whose values at the step's ends show a crossing.
    fn endpoint_crossings(&mut self, step: &AcceptedStep<'_, N>) -> u64 {
        let w = &mut *self.w;
        let mut cand = 0u64;
        for i in 0..self.ng {
            if let Some(s) = pair_crossing(w.specs[i].direction, w.g_a[i], w.g_b[i]) {
                cand |= 1 << i;
                w.sense[i] = s;
                w.brackets[i] = Bracket {
                    lo: step.t,
                    phi_lo: s * w.g_a[i],
                    hi: step.t_new,
                    phi_hi: s * w.g_b[i],
                };
            }
        }
        cand
    }

    /// The sample grid of an accepted step (into `ts[..ns]`): the fixed fractions
    /// [`THETAS`], or, when they would leave a gap wider than
    /// [`Tolerances::graze_resolution`] (for the stage-sampled guards, the widest gap
    /// between stage nodes), a uniform grid with spacing at most the resolution, so that
    /// every excursion at least that long holds a sample.
    fn sample_grid(&mut self, step: &AcceptedStep<'_, N>) {
        let (t, h, res) = (step.t, step.h, self.tol.graze_resolution);
        let w = &mut *self.w;
        let fine =
            res.is_finite() && (h / 9.0 > res || (self.stage_mask != 0 && h * stage_gap() > res));
        if fine {
            // The run loop caps h at (FINE_MAX + 1)·res, so this fits.
            let intervals = ((h / res).ceil() as usize).clamp(1, FINE_MAX + 1);
            self.ns = intervals + 1;
            fill_fine_grid(&mut w.ts[..self.ns], t, h, step.t_new);
        } else {
            self.ns = NS;
            for (j, th) in THETAS.iter().enumerate() {
                w.ts[j + 1] = t + th * h;
            }
        }
        w.ts[0] = t;
        w.ts[self.ns - 1] = step.t_new;
        // Samples inside a stage gap wider than the resolution evaluate every guard.
        if !(fine && self.stage_mask != 0) {
            w.full[..self.ns].fill(false);
            return;
        }
        // The fractions rise with `j`, so the gap holding each one is found by a pointer
        // that only moves forward (as `stage_gap_at`, which scans from the first gap).
        let mut cursor = GapCursor::default();
        for j in 0..self.ns {
            w.full[j] = cursor.width((w.ts[j] - t) / h) * h > res;
        }
    }

    /// Phase B: the grazing pre-screen on the free Hermite interpolant. Returns the
    /// grazing guards to examine on the dense output (those that crossed at the ends
    /// and those whose samples may dip across).
    fn screen_grazing(&mut self, step: &AcceptedStep<'_, N>, cand: u64) -> u64 {
        if self.graze_mask == 0 {
            return 0;
        }
        self.sample_grid(step);
        let on_stages = self.screen_stages(cand);
        let (ng, ns, w) = (self.ng, self.ns, &mut *self.w);
        let (t, h) = (step.t, step.h);
        let mut flagged = (self.graze_mask & cand) | on_stages;
        let mut screen = self.graze_mask & !self.stage_mask & !cand;
        let stage_screen = self.stage_mask & !cand;
        let any_full = w.full[..ns].iter().any(|f| *f);
        if screen == 0 && (stage_screen == 0 || !any_full) {
            return flagged;
        }
        let herm = Hermite::new(t, step.y, step.y_new, h, &w.k[0], &w.k[12]);
        if screen != 0 {
            // Guards proven to stay on one side need no samples (and cannot dip).
            let mut rates = [f64::INFINITY; MAX_GUARDS];
            self.sys
                .guard_rate_bounds(&herm.region(step.y_new), &mut rates[..ng]);
            self.stats.rate_bounds += 1;
            for i in bits(screen) {
                if proven_one_sided(w.specs[i].direction, w.g_a[i], w.g_b[i], rates[i] * h) {
                    screen &= !(1 << i);
                }
            }
            if screen == 0 && (stage_screen == 0 || !any_full) {
                return flagged;
            }
        }
        w.samples[0][..ng].copy_from_slice(&w.g_a[..ng]);
        w.samples[ns - 1][..ng].copy_from_slice(&w.g_b[..ng]);
        let mut evals = 0;
        for j in 1..ns - 1 {
            if screen == 0 && !w.full[j] {
                // Only the stage-gap samples are still needed.
                continue;
            }
            evals += 1;
            // Guards the system leaves unevaluated read as the chord between the step's
            // ends, which has no interior minimum: they are not screened (never stale
            // values from an earlier step).
            let th = (w.ts[j] - t) / h;
            for i in 0..ng {
                w.samples[j][i] = w.g_a[i] + th * (w.g_b[i] - w.g_a[i]);
            }
            let yh = herm.eval(w.ts[j]);
            if w.full[j] {
                self.sys.guards(w.ts[j], &yh, &mut w.samples[j][..ng]);
            } else {
                self.sys
                    .grazing_guards(w.ts[j], &yh, &mut w.samples[j][..ng]);
            }
        }
        self.stats.guard_evals += evals;
        let mut buf = [0.0; NS_MAX];
        let rows = &w.samples[..ns];
        for i in bits(screen) {
            // The column is read in place (no copy per guard and sense).
            if senses(w.specs[i].direction).any(|s| locate::may_cross_by(ns, |k| s * rows[k][i])) {
                flagged |= 1 << i;
            }
        }
        // The stage-sampled guards on the samples that evaluated them (between the
        // step's ends): with the stage nodes, no gap is wider than the resolution.
        for i in bits(stage_screen) {
            for s in senses(w.specs[i].direction) {
                let mut n = 0;
                for j in 0..ns {
                    if j == 0 || j == ns - 1 || w.full[j] {
                        buf[n] = s * w.samples[j][i];
                        n += 1;
                    }
                }
                if locate::may_cross(&buf[..n]) {
                    flagged |= 1 << i;
                }
            }
        }
        flagged
    }

    /// The stage-sampled grazing guards not already crossing (`cand`) whose stage
    /// samples, in node order between the step's exact end values, may dip across.
    fn screen_stages(&mut self, cand: u64) -> u64 {
        let screen = self.stage_mask & !cand;
        let w = &mut *self.w;
        let mut flagged = 0u64;
        for i in bits(screen) {
            w.stage[0][i] = w.g_a[i];
            w.stage[12][i] = w.g_b[i];
            for s in senses(w.specs[i].direction) {
                let phis = STAGE_ORDER.map(|r| s * w.stage[r][i]);
                if locate::may_cross(&phis) {
                    flagged |= 1 << i;
                }
            }
        }
        flagged
    }

    /// Phase C: the flagged grazing guards on the dense output. On a fine grid
    /// ([`Pass::sample_grid`]) the guards are first refined on the fixed [`THETAS`]
    /// grid, as on a coarse step, and only those not found there on the fine grid: a
    /// crossing the fixed samples bracket is located exactly as without the resolution
    /// (so the resolution moves no event it does not add).
    fn refine_grazing(&mut self, flagged: u64, dense: &DenseStep<N>) -> u64 {
        if self.ns == NS {
            return self.refine_on_grid(flagged, dense);
        }
        let ns_fine = self.ns;
        let (t, t_b) = (self.w.ts[0], self.w.ts[ns_fine - 1]);
        let h = dense.step_size();
        for (j, th) in THETAS.iter().enumerate() {
            self.w.ts[j + 1] = t + th * h;
        }
        self.w.ts[NS - 1] = t_b;
        self.ns = NS;
        let found = self.refine_on_grid(flagged, dense);
        if flagged & !found == 0 {
            self.ns = ns_fine;
            return found;
        }
        // The fine grid again (rebuilt, not saved: the same arithmetic as
        // `Pass::sample_grid`).
        fill_fine_grid(&mut self.w.ts[..ns_fine], t, h, t_b);
        self.ns = ns_fine;
        found | self.refine_on_grid(flagged & !found, dense)
    }

    /// [`Pass::refine_grazing`] on the current grid `ts[..ns]`: samples, then Brent's
    /// minimiser on an interior dip. Returns the guards found to cross; their brackets
    /// replace the endpoint ones.
    fn refine_on_grid(&mut self, flagged: u64, dense: &DenseStep<N>) -> u64 {
        let (ng, ns, sys, w) = (self.ng, self.ns, self.sys, &mut *self.w);
        let mut probe = Probe::new(sys, dense, ng);
        w.samples[0][..ng].copy_from_slice(&w.g_a[..ng]);
        w.samples[ns - 1][..ng].copy_from_slice(&w.g_b[..ng]);
        // Only the flagged guards, one by one (`HybridOde::guard`): a cheap kinematic
        // guard must not pay for the full guard vector.
        for j in 1..ns - 1 {
            let y = dense.eval(w.ts[j]);
            for i in bits(flagged) {
                w.samples[j][i] = sys.guard(i, w.ts[j], &y);
                probe.evals += 1;
            }
        }
        let mut found = 0u64;
        let mut buf = [0.0; NS_MAX];
        for i in bits(flagged) {
            let mut best: Option<(f64, Bracket)> = None;
            for s in senses(w.specs[i].direction) {
                let phis = normalised(&w.samples[..ns], i, s, &mut buf);
                let refine = |lo: f64, x0: f64, f0: f64, hi: f64| {
                    locate::find_dip(|tt| probe.phi(i, s, tt), lo, x0, f0, hi, MIN_MAX_ITER)
                };
                if let Some(b) = locate::earliest_bracket(&w.ts[..ns], phis, Some(refine))
                    && best.is_none_or(|(_, bb)| b.hi < bb.hi)
                {
                    best = Some((s, b));
                }
            }
            if let Some((s, b)) = best {
                found |= 1 << i;
                w.sense[i] = s;
                w.brackets[i] = b;
            }
        }
        self.stats.guard_evals += probe.evals;
        found
    }

    /// Phase D: the earliest crossing among the candidates, on the dense output, and
    /// the guards that fire with it.
    fn locate_earliest(&mut self, cand: u64, dense: &DenseStep<N>, t_new: f64) -> LocatedEvent {
        let (ng, w) = (self.ng, &*self.w);
        let mut t_cross = [f64::INFINITY; MAX_GUARDS];
        let mut t_best = f64::INFINITY;
        let mut probe = Probe::new(self.sys, dense, ng);
        for i in bits(cand) {
            let (b, s) = (w.brackets[i], w.sense[i]);
            let limit = t_best + SIMULTANEOUS_EVENT_WINDOW;
            let (hi, phi_hi) = if limit < b.hi {
                // Only a crossing before `limit` can matter.
                if limit <= b.lo {
                    continue;
                }
                let v = probe.phi(i, s, limit);
                if v > 0.0 {
                    continue;
                }
                (limit, v)
            } else {
                (b.hi, b.phi_hi)
            };
            let phi = |tt| probe.phi(i, s, tt);
            let (tr, _) = locate::find_crossing(phi, b.lo, b.phi_lo, hi, phi_hi, ROOT_MAX_ITER);
            t_cross[i] = tr;
            t_best = t_best.min(tr);
        }
        self.stats.guard_evals += probe.evals;
        let t_star = t_best;
        let tie = 2.0 * locate::time_tolerance(t_star);
        let mut fired = 0u64;
        let mut cause = usize::MAX;
        let mut cap = t_new;
        for i in bits(cand) {
            if t_cross[i] <= t_star + SIMULTANEOUS_EVENT_WINDOW {
                fired |= 1 << i;
                cap = cap.min(w.brackets[i].hi);
                if cause == usize::MAX && t_cross[i] <= t_star + tie {
                    cause = i;
                }
            }
        }
        if cause >= ng {
            // Unreachable by construction (the earliest candidate satisfies the tie
            // test); kept so that no input can make the event path panic.
            cause = cand.trailing_zeros() as usize;
            fired |= 1 << cause;
        }
        LocatedEvent {
            t_star,
            cause,
            fired,
            cap: cap.max(t_star),
        }
    }

    /// Locates the earliest crossing of the candidates `cand` of an accepted step,
    /// produces the event state and hands the dense output, cut at the event, to the
    /// observer.
    fn finish_on_event<O: FnMut(&DenseStep<N>)>(
        &mut self,
        step: &AcceptedStep<'_, N>,
        mut dense: DenseStep<N>,
        cand: u64,
        observer: Option<&mut O>,
    ) -> SegmentEnd<N> {
        let event = self.locate_earliest(cand, &dense, step.t_new);
        let (t_ev, mut y_ev, fired) = self.event_state(step, &dense, &event);
        self.quadratures_to(step, &dense, t_ev, &mut y_ev);
        dense.t_b = t_ev;
        if let Some(obs) = observer {
            obs(&dense);
        }
        self.stats.events += 1;
        SegmentEnd {
            t: t_ev,
            y: y_ev,
            cause: StopCause::Guard(event.cause),
            fired,
        }
    }

    /// With [`EventState::Interpolant`], the quadrature components (those past
    /// [`HybridOde::error_components`]) of the event state at `t_ev`, integrated afresh
    /// over `[t, t_ev]` by 6-point Gauss–Legendre on the dense output
    /// ([`HybridOde::quadrature_rates`]). Their interpolant spans the whole accepted
    /// step, and a kink of their integrand after the event (the next event, which ends
    /// a segment so that the kink is not integrated over) would spoil it; the error
    /// controlled components are smooth there and keep the interpolated values.
    fn quadratures_to(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        t_ev: f64,
        y_ev: &mut [f64; N],
    ) {
        let n_err = self.sys.error_components().clamp(1, N);
        if self.mode != EventState::Interpolant || n_err == N || t_ev >= step.t_new {
            return;
        }
        let (half, mid) = (0.5 * (t_ev - step.t), 0.5 * (t_ev + step.t));
        let mut sum = [0.0; N];
        let mut rates = [0.0; N];
        for (x, w) in GAUSS_LEGENDRE_6 {
            for sign in [-1.0, 1.0] {
                let tt = mid + sign * x * half;
                self.sys.quadrature_rates(tt, &dense.eval(tt), &mut rates);
                for i in n_err..N {
                    sum[i] += w * rates[i];
                }
            }
        }
        self.stats.quadrature_evals += 12;
        for i in n_err..N {
            y_ev[i] = step.y[i] + half * sum[i];
        }
    }

    /// The state and guards at `tt` inside the accepted step: a real DOP853 step from
    /// its start ([`EventState::Restep`]; `k[0]` still holds f(t, y)) or the dense
    /// output ([`EventState::Interpolant`]); the step's end at or after `t_new`.
    fn state_at(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        tt: f64,
        g: &mut [f64; MAX_GUARDS],
    ) -> [f64; N] {
        let (sys, ng) = (self.sys, self.ng);
        if tt >= step.t_new {
            *g = self.w.g_b;
            return *step.y_new;
        }
        let y = match self.mode {
            EventState::Interpolant => dense.eval(tt),
            EventState::Restep => {
                let (ye, err) = rk_step(
                    sys,
                    step.t,
                    step.y,
                    tt - step.t,
                    &mut self.w.k,
                    &self.tol,
                    self.stats,
                );
                self.stats.event_steps += 1;
                // A non-finite sub-step of a finite accepted step needs a pathological
                // f; fall back to the interpolant.
                if err.is_finite() { ye } else { dense.eval(tt) }
            }
        };
        sys.guards(tt, &y, &mut g[..ng]);
        self.stats.guard_evals += 1;
        y
    }

    /// The fired guards still on their near side at guard values `g`.
    fn near_side(&self, fired: u64, g: &[f64; MAX_GUARDS]) -> u64 {
        bits(fired)
            .filter(|&i| self.w.sense[i] * g[i] > 0.0 || !g[i].is_finite())
            .fold(0u64, |m, i| m | (1 << i))
    }

    /// Slopes of the fired guards (normalised) just before t*, from the interpolant.
    fn slopes_near(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        event: &LocatedEvent,
    ) -> [f64; MAX_GUARDS] {
        let t_star = event.t_star;
        let tol_t = locate::time_tolerance(t_star);
        let mut slope = [0.0f64; MAX_GUARDS];
        let mut probe = Probe::new(self.sys, dense, self.ng);
        let delta = (1e-6 * (step.t_new - step.t))
            .max(64.0 * tol_t)
            .min(t_star - step.t);
        if delta > 0.0 {
            let g1 = *probe.all(t_star);
            let g0 = *probe.all(t_star - delta);
            for i in bits(event.fired) {
                slope[i] = self.w.sense[i] * (g1[i] - g0[i]) / delta;
            }
        }
        self.stats.guard_evals += probe.evals;
        slope
    }

    /// Phase E: the state at the event, moved forward (bounded secant iterations, never
    /// past the cap) until the fired guards are on their far side. Returns the time,
    /// the state and the fired mask (fired guards other than the cause that could not
    /// be brought to the far side are dropped; they will fire in the next segment).
    fn event_state(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        event: &LocatedEvent,
    ) -> (f64, [f64; N], u64) {
        let (t_star, fired) = (event.t_star, event.fired);
        let mut g = [0.0; MAX_GUARDS];
        let y_ev = self.state_at(step, dense, t_star, &mut g);
        let near = self.near_side(fired, &g);
        if near == 0 {
            return (t_star, y_ev, fired);
        }
        let slope = self.slopes_near(step, dense, event);
        self.push_to_far_side(step, dense, event, (y_ev, g, near), slope)
    }

    /// The secant iterations of [`Pass::event_state`], from the state `at_star` (state,
    /// guards, near-side mask) at t*.
    fn push_to_far_side(
        &mut self,
        step: &AcceptedStep<'_, N>,
        dense: &DenseStep<N>,
        event: &LocatedEvent,
        at_star: ([f64; N], [f64; MAX_GUARDS], u64),
        mut slope: [f64; MAX_GUARDS],
    ) -> (f64, [f64; N], u64) {
        let (t_star, fired, cap) = (event.t_star, event.fired, event.cap);
        let cause_bit = 1u64 << event.cause;
        let tol_t = locate::time_tolerance(t_star);
        let (mut y_ev, mut g, mut near) = at_star;
        let mut t_lo = t_star;
        let mut phi_lo = [0.0f64; MAX_GUARDS];
        for i in bits(fired) {
            phi_lo[i] = self.w.sense[i] * g[i];
        }
        let mut t_ev = t_star;
        let mut best: Option<(f64, [f64; N], u64)> = None;
        let mut dt_prev = 0.0f64;
        for _ in 0..MAX_PUSH {
            let mut dt = 0.0f64;
            for i in bits(near) {
                dt = dt.max(if slope[i] < 0.0 && phi_lo[i].is_finite() {
                    1.25 * phi_lo[i] / -slope[i]
                } else {
                    2.0 * dt_prev
                });
            }
            dt = dt.max(tol_t).max(2.0 * dt_prev);
            let t_try = (t_lo + dt).min(cap);
            if t_try <= t_lo {
                break;
            }
            let y_try = self.state_at(step, dense, t_try, &mut g);
            let near_try = self.near_side(fired, &g);
            t_ev = t_try;
            y_ev = y_try;
            near = near_try;
            if near_try & cause_bit == 0 {
                best = Some((t_try, y_try, near_try));
                if near_try == 0 {
                    break;
                }
            }
            // Secant update of the slopes from the two values.
            for i in bits(fired) {
                let phi = self.w.sense[i] * g[i];
                let s = (phi - phi_lo[i]) / (t_try - t_lo);
                if s < 0.0 && s.is_finite() {
                    slope[i] = s;
                }
                phi_lo[i] = phi;
            }
            t_lo = t_try;
            dt_prev = dt;
            if t_try >= cap {
                break;
            }
        }
        match best {
            Some((tb, yb, nb)) => (tb, yb, fired & !nb),
            // The cause guard never reached the far side (a crossing shallower than the
            // interpolation error): return the last attempt.
            None => (t_ev, y_ev, (fired & !near) | cause_bit),
        }
    }
}

#[cfg(test)]
mod tests {
    mod hermite_region {
        use super::super::{Direction, Hermite, proven_one_sided};
        use proptest::prelude::*;

        proptest! {
            /// The box and the rate bounds hold along the interpolant (sampled at 401
            /// points; rates from difference quotients between neighbours).
            #[test]
            fn region_contains_the_interpolant(
                ya in -3.0f64..3.0, yb in -3.0f64..3.0,
                fa in -50.0f64..50.0, fb in -50.0f64..50.0,
                t in -1.0f64..1.0, h in 1e-4f64..0.2,
            ) {
                let herm = Hermite::<1>::new(t, &[ya], &[yb], h, &[fa], &[fb]);
                let r = herm.region(&[yb]);
                let n = 400;
                let mut prev = ya;
                for k in 0..=n {
                    let tk = t + h * f64::from(k) / f64::from(n);
                    let y = herm.eval(tk)[0];
                    prop_assert!(r.y_lo[0] <= y && y <= r.y_hi[0], "{y} outside {r:?}");
                    if k > 0 {
                        let slope = (y - prev).abs() / (h / f64::from(n));
                        prop_assert!(slope <= r.rate[0] * (1.0 + 1e-6) + 1e-9, "{slope} > {}", r.rate[0]);
                    }
                    prev = y;
                }
            }
        }

        #[test]
        fn one_sided_proofs() {
            // Near side both ends, cones meet above zero: proven; below: not.
            assert!(proven_one_sided(Direction::Falling, 1.0, 1.0, 1.9));
            assert!(!proven_one_sided(Direction::Falling, 1.0, 1.0, 2.1));
            // A far-side start is not a near-side proof, and its cones may rise above 0.
            assert!(!proven_one_sided(Direction::Falling, -1.0, 1.0, 0.0));
            assert!(proven_one_sided(Direction::Falling, -1.0, -1.0, 1.9));
            assert!(!proven_one_sided(Direction::Falling, -1.0, -1.0, 2.1));
            // Either direction needs both senses: a constant zero (no torque) is proven.
            assert!(proven_one_sided(Direction::Either, 0.0, 0.0, 0.0));
            assert!(proven_one_sided(Direction::Either, 0.5, 0.5, 0.9));
            assert!(!proven_one_sided(Direction::Either, 0.0, 0.0, 1e-300));
            assert!(!proven_one_sided(
                Direction::Rising,
                -1.0,
                -1.0,
                f64::INFINITY
            ));
            assert!(!proven_one_sided(Direction::Rising, -1.0, -1.0, f64::NAN));
        }
    }

    mod gap_cursor {
        use super::super::{GapCursor, STAGE_NODES, stage_gap_at, stage_node};
        use proptest::prelude::*;

        #[test]
        fn stage_nodes_follow_the_stage_order() {
            for (j, &r) in super::super::STAGE_ORDER.iter().enumerate() {
                assert_eq!(STAGE_NODES[j], stage_node(r));
            }
            assert!(STAGE_NODES.windows(2).all(|p| p[0] < p[1]));
        }

        proptest! {
            /// On rising fractions (nodes themselves included, where two gaps meet) the
            /// cursor gives the width the scan from the first gap gives.
            #[test]
            fn cursor_matches_the_scan(
                mut ths in proptest::collection::vec(-0.1f64..1.1, 1..60),
                nodes in proptest::collection::vec(0usize..12, 0..6),
            ) {
                ths.extend(nodes.iter().map(|&j| STAGE_NODES[j]));
                ths.sort_by(f64::total_cmp);
                let mut cursor = GapCursor::default();
                for &th in &ths {
                    prop_assert_eq!(cursor.width(th), stage_gap_at(th));
                }
            }
        }
    }

    use super::*;

    /// Full `A` matrix (16×16, row 12 = B) from the sparse rows used by the stepper.
    fn full_a() -> [[f64; 16]; 16] {
        let mut a = [[0.0; 16]; 16];
        fn put<const M: usize>(a: &mut [[f64; 16]; 16], r: usize, row: &[(usize, f64); M]) {
            for &(j, v) in row {
                assert!(j < r, "row {r} refers to later stage {j}");
                a[r][j] = v;
            }
        }
        put(&mut a, 1, &A1);
        put(&mut a, 2, &A2);
        put(&mut a, 3, &A3);
        put(&mut a, 4, &A4);
        put(&mut a, 5, &A5);
        put(&mut a, 6, &A6);
        put(&mut a, 7, &A7);
        put(&mut a, 8, &A8);
        put(&mut a, 9, &A9);
        put(&mut a, 10, &A10);
        put(&mut a, 11, &A11);
        put(&mut a, 12, &B);
        put(&mut a, 13, &A13);
        put(&mut a, 14, &A14);
        put(&mut a, 15, &A15);
        a
    }

    fn weights<const M: usize>(row: &[(usize, f64); M]) -> [f64; 16] {
        let mut w = [0.0; 16];
        for &(j, v) in row {
            w[j] = v;
        }
        w
    }

    fn dot(a: &[f64; 16], b: &[f64; 16]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    fn cpow(k: i32) -> [f64; 16] {
        C.map(|c| c.powi(k))
    }

    fn matvec(a: &[[f64; 16]; 16], v: &[f64; 16]) -> [f64; 16] {
        let mut out = [0.0; 16];
        for (o, row) in out.iter_mut().zip(a) {
            *o = dot(row, v);
        }
        out
    }

    fn hadamard(a: &[f64; 16], b: &[f64; 16]) -> [f64; 16] {
        let mut out = [0.0; 16];
        for i in 0..16 {
            out[i] = a[i] * b[i];
        }
        out
    }

    // The coefficients carry ~30 digits; in f64 the conditions hold to rounding of
    // sums of terms up to |a_ij| ~ 5e2, hence 1e-12 absolute.
    const TOL: f64 = 1e-12;

    #[test]
    fn row_sums_equal_nodes() {
        let a = full_a();
        for (r, row) in a.iter().enumerate() {
            let s: f64 = row.iter().sum();
            assert!((s - C[r]).abs() < TOL, "row {r}: {s} vs {}", C[r]);
        }
    }

    #[test]
    fn eighth_order_conditions_on_selected_trees() {
        let a = full_a();
        let b = weights(&B);
        // Bushy trees: Σ b c^k = 1/(k+1), k ≤ 7.
        for k in 0..8 {
            let v = dot(&b, &cpow(k));
            assert!((v - 1.0 / (k + 1) as f64).abs() < TOL, "b·c^{k} = {v}");
        }
        // Σ b c^m (A c^k) = 1/((m+k+2)(k+1)), order m+k+2 ≤ 8.
        for k in 0..7 {
            let ack = matvec(&a, &cpow(k));
            for m in 0..(7 - k) {
                let v = dot(&b, &hadamard(&cpow(m), &ack));
                let exact = 1.0 / (((m + k + 2) * (k + 1)) as f64);
                assert!(
                    (v - exact).abs() < TOL,
                    "b·c^{m}·(A c^{k}) = {v} vs {exact}"
                );
            }
        }
        // Σ b (A A c^k) = 1/((k+1)(k+2)(k+3)), order k+3 ≤ 8.
        for k in 0..6 {
            let v = dot(&b, &matvec(&a, &matvec(&a, &cpow(k))));
            let exact = 1.0 / (((k + 1) * (k + 2) * (k + 3)) as f64);
            assert!((v - exact).abs() < TOL, "b·A·A·c^{k} = {v}");
        }
        // Σ b (A c)(A c) = 1/(8·... ) order 5 tree [[τ],[τ]]: γ = 5·2·2 = 20.
        let ac = matvec(&a, &cpow(1));
        let v = dot(&b, &hadamard(&ac, &ac));
        assert!((v - 1.0 / 20.0).abs() < TOL, "b·(Ac)² = {v}");
    }

    #[test]
    fn embedded_estimators_have_their_orders() {
        // err5 = (b − b̂5)·k vanishes on quadrature up to degree 4; err3 up to degree 2.
        let e5 = weights(&E5);
        let mut e3 = weights(&B);
        for &(j, v) in &BHH {
            e3[j] -= v;
        }
        for k in 0..5 {
            let v = dot(&e5, &cpow(k));
            assert!(v.abs() < TOL, "E5·c^{k} = {v}");
        }
        for k in 0..3 {
            let v = dot(&e3, &cpow(k));
            assert!(v.abs() < TOL, "E3·c^{k} = {v}");
        }
        // And they are not identically zero at the next degree.
        assert!(dot(&e3, &cpow(3)).abs() > 1e-6);
    }

    /// Dense-output weights b_i(θ) such that y(θ) = y0 + h Σ b_i(θ) k_i.
    fn dense_weights(th: f64) -> [f64; 16] {
        let b = weights(&B);
        let d: Vec<[f64; 16]> = D.iter().map(weights).collect();
        let x1 = 1.0 - th;
        // F0 = Δ/h = b, F1 = e0 − b, F2 = 2b − (e12 + e0), F3.. = D rows.
        let mut e0 = [0.0; 16];
        e0[0] = 1.0;
        let mut e12 = [0.0; 16];
        e12[12] = 1.0;
        let mut out = [0.0; 16];
        for i in 0..16 {
            let f0 = b[i];
            let f1 = e0[i] - b[i];
            let f2 = 2.0 * b[i] - (e12[i] + e0[i]);
            out[i] = th
                * (f0
                    + x1 * (f1
                        + th * (f2
                            + x1 * (d[0][i] + th * (d[1][i] + x1 * (d[2][i] + th * d[3][i]))))));
        }
        out
    }

    #[test]
    fn dense_output_order_conditions() {
        let a = full_a();
        for th in [0.1, 0.3, 0.5, 0.77, 0.95] {
            let w = dense_weights(th);
            for k in 0..7 {
                let v = dot(&w, &cpow(k));
                let exact = th.powi(k + 1) / (k + 1) as f64;
                assert!(
                    (v - exact).abs() < 1e-11,
                    "θ={th}: b(θ)·c^{k} = {v} vs {exact}"
                );
            }
            for k in 0..6 {
                let v = dot(&w, &matvec(&a, &cpow(k)));
                let exact = th.powi(k + 2) / ((k + 1) * (k + 2)) as f64;
                assert!(
                    (v - exact).abs() < 1e-11,
                    "θ={th}: b(θ)·A·c^{k} = {v} vs {exact}"
                );
            }
        }
    }
}
