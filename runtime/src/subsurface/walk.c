/*
 * runtime/src/subsurface/walk.c - path-traced subsurface scattering: a
 * volumetric random walk with exponential or non-exponential ("bleed") free
 * flights and Henyey-Greenstein scattering (REFERENCES.md sec. 11.4-11.5), and
 * the walk's albedo inversion from its committed table (walk_table.c).
 *
 * Bleed. Flights follow a Lomax (Pareto II) law in optical depth tau =
 * sigma_t t with mean 1 for every bleed: transmittance T(tau) = (1 + tau/c)^-beta,
 * c = beta - 1, beta = 1 + 2 / bleed. It is an exponential whose rate is
 * Gamma-distributed (a mixture of media of different densities), tends to
 * e^-tau as bleed -> 0, and keeps the flight variance finite (beta >= 3 at
 * bleed 1, three times the exponential's variance), so the walk stays diffusive
 * and the albedo table smooth; bleed moves energy into both very short flights
 * (sharper detail) and very long ones (light bleeds further). Following
 * Bitterli et al. 2018, a flight that starts at the surface uses the
 * equilibrium density T(tau) / mean (Lomax with shape beta - 1), flights from a
 * scattering event use -dT/dtau (shape beta); an escape is a flight longer than
 * the distance to the surface. For bleed 0 both are e^-tau.
 *
 * Spectral: one hero channel per walk samples every flight; each channel's
 * estimate is weighted by the balance heuristic over the whole path's
 * densities (walk_state below), which bounds it by the channel count times
 * its own throughput. (A balance per flight, tried first, lets the weights of
 * a long walk multiply into a heavy tail: with extinctions 1 : 3 : 10 it gave
 * a visibly low mean at 3e5 walks.)
 */
#include <math.h>
#include <string.h>

#include "sss.h"
#include "../lobes/lobe.h"

double sss_reduced_albedo(double alpha, double g) { return alpha * (1 - g) / (1 - alpha * g); }
double sss_unreduced_albedo(double ar, double g) { return ar / (1 - g + g * ar); }

/* Flight law of one channel: shape 0 is exponential. */
typedef struct flight_law {
    double shape, scale;
} flight_law;

static double flight_sample(flight_law f, double sigma_t, double u)
{
    double tau = f.shape > 0 ? f.scale * expm1(-log1p(-u) / f.shape) : -log1p(-u);
    return tau / sigma_t;
}

static double flight_pdf(flight_law f, double sigma_t, double t)
{
    double tau = sigma_t * t;
    if (f.shape > 0)
        return sigma_t * (f.shape / f.scale) * pow(1 + tau / f.scale, -f.shape - 1);
    return sigma_t * exp(-tau);
}

static double flight_survival(flight_law f, double sigma_t, double t)
{
    double tau = sigma_t * t;
    return f.shape > 0 ? pow(1 + tau / f.scale, -f.shape) : exp(-tau);
}

/* Any unit vector perpendicular to unit n, and their cross product. */
static void frame_of(vec3 n, vec3 *t, vec3 *s)
{
    float sign = n.z >= 0 ? 1.0f : -1.0f; /* Duff et al. 2017 */
    float a = -1 / (sign + n.z), bb = n.x * n.y * a;
    *t = v3(1 + sign * n.x * n.x * a, sign * bb, -sign * n.x);
    *s = v3(bb, sign + n.y * n.y * a, -n.y);
}

/* Henyey-Greenstein: a direction about w with mean cosine g (|g| < 1e-3: uniform). */
static vec3 hg_sample(vec3 w, double g, double u1, double u2)
{
    double c;
    if (fabs(g) < 1e-3) {
        c = 1 - 2 * u1;
    } else {
        double q = (1 - g * g) / (1 - g + 2 * g * u1);
        c = (1 + g * g - q * q) / (2 * g);
    }
    c = c < -1 ? -1 : (c > 1 ? 1 : c);
    double sn = sqrt(fmax(0, 1 - c * c));
    float sp, cp;
    sincos_turn((float)u2, &sp, &cp);
    vec3 t, s;
    frame_of(w, &t, &s);
    vec3 d = v3_add(v3_add(v3_scale(t, (float)(sn * cp)), v3_scale(s, (float)(sn * sp))),
                    v3_scale(w, (float)c));
    return v3_normalize(d);
}

mtl_vec3 mtl_bssrdf_entry_direction(mtl_vec3 n, float u1, float u2)
{
    vec3 nn = v3_normalize(n), t, s;
    if (nn.x == 0 && nn.y == 0 && nn.z == 0)
        return v3(0, 0, 0);
    frame_of(nn, &t, &s);
    float r = sqrtf(clampf_nan(u1, 0, 1, 0)), sp, cp;
    sincos_turn(u2, &sp, &cp);
    float z = sqrtf(fmaxf(0, 1 - r * r));
    vec3 d = v3_add(v3_add(v3_scale(t, r * cp), v3_scale(s, r * sp)), v3_scale(nn, -z));
    return v3_normalize(d);
}

/* The walk's state. Spectral MIS at the level of the whole path: one hero
 * channel, picked uniformly among the n live channels, samples every flight;
 * ratio[k] is the path's density under channel k's flights over its density
 * under the hero's (1 for the hero), so the estimate of channel k is
 * alpha_k^bounces ratio[k] / mean_j ratio[j] (one-sample MIS, balance
 * heuristic, Veach 1997), at most n times the channel's own throughput. */
typedef struct walk_state {
    vec3 p, w;
    double ratio[3], albedo_prod[3], rr; /* rr: 1 / Russian-roulette survival so far */
    uint32_t live;
    int nlive, hero;
} walk_state;

static int pick_live(uint32_t live, int nlive, float u)
{
    int k = (int)(clampf_nan(u, 0, 1, 0) * (float)nlive);
    k = k < nlive ? k : nlive - 1;
    for (int i = 0; i < 3; i++)
        if ((live & (1u << i)) && k-- == 0)
            return i;
    return 0;
}

/* Ratios stay in [RATIO_MIN, RATIO_MAX]: far beyond what can change a
 * weight (a channel whose ratio is 1e-200 of the others' contributes 0). */
#define RATIO_MAX 1e200
#define RATIO_MIN 1e-200

/* Multiply ratio[k] by x_k / x_hero for the live channels. */
static void ratio_update(walk_state *s, const double x[3])
{
    double h = x[s->hero];
    for (int i = 0; i < 3; i++) {
        if (!(s->live & (1u << i)) || i == s->hero)
            continue;
        double r = h > 0 ? s->ratio[i] * x[i] / h : RATIO_MAX;
        s->ratio[i] = r > RATIO_MAX ? RATIO_MAX : (r < RATIO_MIN ? 0 : r);
    }
}

/* Channel k's weight so far: alpha_k^n ratio[k] / mean_j ratio[j] times rr. */
static double walk_weight(const walk_state *s, int k)
{
    if (!(s->live & (1u << k)))
        return 0;
    double mean = 0;
    for (int i = 0; i < 3; i++)
        if (s->live & (1u << i))
            mean += s->ratio[i] / s->nlive;
    return mean > 0 ? s->rr * s->albedo_prod[k] * s->ratio[k] / mean : 0;
}

/* Russian roulette with survival probability min(1, largest weight). */
static int roulette(walk_state *s, float u)
{
    double q = fmax(walk_weight(s, 0), fmax(walk_weight(s, 1), walk_weight(s, 2)));
    if (q >= 1)
        return 1;
    if (!(u < q))
        return 0;
    s->rr /= q;
    return 1;
}

static int walk_exit(const mtl_bssrdf *b, const walk_state *s, double th, vec3 n, int bounces,
                     mtl_bssrdf_walk_result *out)
{
    out->position = v3_add(s->p, v3_scale(s->w, (float)th));
    out->normal = n;
    out->direction = s->w;
    float v[3];
    for (int i = 0; i < 3; i++) {
        double x = b->gain * b->ch[i].lod_weight * walk_weight(s, i);
        v[i] = (x >= 0 && x <= 3.0e38) ? (float)x : 0;
    }
    out->weight = rgb_make(v[0], v[1], v[2]);
    out->bounces = bounces;
    return v[0] > 0 || v[1] > 0 || v[2] > 0;
}

static void walk_start(const mtl_bssrdf *b, walk_state *s, float u)
{
    s->live = 0, s->nlive = 0, s->rr = 1;
    for (int i = 0; i < 3; i++) {
        s->ratio[i] = 1, s->albedo_prod[i] = 1;
        if ((b->active & (1u << i)) && b->ch[i].sigma_t > 0)
            s->live |= 1u << i, s->nlive++;
    }
    s->hero = s->nlive > 0 ? pick_live(s->live, s->nlive, u) : 0;
}

int mtl_bssrdf_walk(const mtl_bssrdf *b, const mtl_bssrdf_walk_ops *ops, mtl_vec3 position,
                    mtl_vec3 direction, mtl_bssrdf_walk_result *out)
{
    memset(out, 0, sizeof *out);
    walk_state s = {.p = position, .w = v3_normalize(direction)};
    if (!ops || !ops->intersect || !ops->uniform || (s.w.x == 0 && s.w.y == 0 && s.w.z == 0))
        return 0;
    walk_start(b, &s, ops->uniform(ops->user));
    int cap = ops->max_bounces > 0 ? ops->max_bounces : MTL_BSSRDF_WALK_MAX_BOUNCES;
    flight_law from_surface = {b->beta > 0 ? b->beta - 1 : 0, b->beta - 1};
    flight_law from_medium = {b->beta, b->beta - 1};
    for (int bounce = 0; bounce <= cap && s.nlive > 0; bounce++) {
        flight_law f = bounce == 0 ? from_surface : from_medium;
        double t = flight_sample(f, b->ch[s.hero].sigma_t, ops->uniform(ops->user)), x[3];
        float th = 0, tmax = t < 3.0e38 ? (float)t : 3.0e38f;
        vec3 n = v3(0, 0, 0);
        if (ops->intersect(ops->user, s.p, s.w, tmax, &th, &n) && th <= tmax) {
            for (int i = 0; i < 3; i++)
                x[i] = (s.live & (1u << i)) ? flight_survival(f, b->ch[i].sigma_t, th) : 0;
            ratio_update(&s, x);
            return walk_exit(b, &s, th, n, bounce, out) ? 1 : (memset(out, 0, sizeof *out), 0);
        }
        if (!(t < 3.0e38))
            return 0; /* a flight to infinity without a surface: the medium is open */
        for (int i = 0; i < 3; i++) {
            x[i] = (s.live & (1u << i)) ? flight_pdf(f, b->ch[i].sigma_t, t) : 0;
            s.albedo_prod[i] *= b->ch[i].single_albedo;
        }
        ratio_update(&s, x);
        s.p = v3_add(s.p, v3_scale(s.w, (float)t));
        s.w = hg_sample(s.w, b->g, ops->uniform(ops->user), ops->uniform(ops->user));
        if (bounce + 1 >= MTL_BSSRDF_WALK_RR_START && !roulette(&s, ops->uniform(ops->user)))
            return 0;
    }
    return 0;
}

/* ------------------------------------------------------------- the table -- */

/* Position of v among n increasing nodes: index i (0..n-2) and fraction. */
static int node_of(const float *nodes, int n, double v, double *frac)
{
    if (v <= nodes[0]) { *frac = 0; return 0; }
    if (v >= nodes[n - 1]) { *frac = 1; return n - 2; }
    int i = 0;
    while (i < n - 2 && v > nodes[i + 1])
        i++;
    *frac = (v - nodes[i]) / (nodes[i + 1] - nodes[i]);
    return i;
}

/* Cubic Hermite through (nodes, vals) at v with finite-difference
 * (Catmull-Rom) tangents on non-uniform nodes, one-sided at the ends. */
static double cubic_at(const float *nodes, const double *vals, int n, double v)
{
    double f;
    int i = node_of(nodes, n, v, &f);
    double h = nodes[i + 1] - nodes[i];
    double m0 = i > 0 ? (vals[i + 1] - vals[i - 1]) / (nodes[i + 1] - nodes[i - 1])
                      : (vals[i + 1] - vals[i]) / h;
    double m1 = i + 2 < n ? (vals[i + 2] - vals[i]) / (nodes[i + 2] - nodes[i])
                          : (vals[i + 1] - vals[i]) / h;
    double f2 = f * f, f3 = f2 * f;
    return (2 * f3 - 3 * f2 + 1) * vals[i] + (f3 - 2 * f2 + f) * h * m0 +
           (-2 * f3 + 3 * f2) * vals[i + 1] + (f3 - f2) * h * m1;
}

/* The table's column A(x_k) at (g, bleed): cubic in g, then cubic in bleed. */
static void table_column(double g, double bleed, double col[SSS_TABLE_NX])
{
    for (int k = 0; k < SSS_TABLE_NX; k++) {
        double byb[SSS_TABLE_NB];
        for (int i = 0; i < SSS_TABLE_NB; i++) {
            double byg[SSS_TABLE_NG];
            for (int j = 0; j < SSS_TABLE_NG; j++)
                byg[j] = sss_walk_table[i][j][k];
            byb[i] = cubic_at(sss_table_g, byg, SSS_TABLE_NG, g);
        }
        col[k] = cubic_at(sss_table_bleed, byb, SSS_TABLE_NB, bleed);
    }
}

/* Monotone (Fritsch-Carlson) cubic through the column at x in [0, 1]. */
static double column_at(const double col[SSS_TABLE_NX], double x)
{
    const double h = 1.0 / (SSS_TABLE_NX - 1);
    double t = x / h;
    int i = (int)t;
    if (i >= SSS_TABLE_NX - 1) i = SSS_TABLE_NX - 2;
    if (i < 0) i = 0;
    double f = t - i, m[2];
    for (int e = 0; e < 2; e++) {
        int k = i + e;
        double dl = k > 0 ? col[k] - col[k - 1] : col[1] - col[0];
        double dr = k < SSS_TABLE_NX - 1 ? col[k + 1] - col[k] : dl;
        m[e] = (dl * dr <= 0) ? 0 : 2 * dl * dr / (dl + dr); /* harmonic mean: monotone */
    }
    double f2 = f * f, f3 = f2 * f;
    return (2 * f3 - 3 * f2 + 1) * col[i] + (f3 - 2 * f2 + f) * m[0] + (-2 * f3 + 3 * f2) * col[i + 1] +
           (f3 - f2) * m[1];
}

float mtl_bssrdf_walk_albedo(float alpha, float g, float bleed)
{
    double a = clampf_nan(alpha, 0, 1, 0), gg = clampf_nan(g, -MTL_BSSRDF_MAX_G, MTL_BSSRDF_MAX_G, 0);
    double col[SSS_TABLE_NX];
    table_column(gg, clampf_nan(bleed, 0, 1, 0), col);
    double v = column_at(col, sqrt(fmax(0, 1 - sss_reduced_albedo(a, gg))));
    return (float)(v < 0 ? 0 : (v > 1 ? 1 : v));
}

void sss_walk_column(double g, double bleed, double col[SSS_TABLE_NX])
{
    table_column(clampf_nan((float)g, -MTL_BSSRDF_MAX_G, MTL_BSSRDF_MAX_G, 0),
                 clampf_nan((float)bleed, 0, 1, 0), col);
}

/* alpha for target A from a column at g: bisection of the monotone cubic in x. */
double sss_walk_invert(const double col[SSS_TABLE_NX], double A, double g)
{
    double target = clampf_nan((float)A, 0, MTL_BSSRDF_MAX_ALBEDO, 0);
    if (target <= 0)
        return 0;
    double lo = 0, hi = 1; /* A falls as x grows */
    for (int i = 0; i < 40; i++) {
        double x = 0.5 * (lo + hi);
        if (column_at(col, x) > target) lo = x; else hi = x;
    }
    double x = 0.5 * (lo + hi);
    return sss_unreduced_albedo(1 - x * x, g);
}

float mtl_bssrdf_walk_single_albedo(float A, float g, float bleed)
{
    double gg = clampf_nan(g, -MTL_BSSRDF_MAX_G, MTL_BSSRDF_MAX_G, 0);
    double col[SSS_TABLE_NX];
    sss_walk_column(gg, bleed, col);
    return (float)sss_walk_invert(col, A, gg);
}
