/*
 * tests/reference/ref_stack.c - the physical stack: a rough dielectric coat
 * (ref_interface.c) over any base block, by position-free Monte Carlo (Guo,
 * Hasan & Zhao 2018, sec. 4; the structure of pbrt-v4's LayeredBxDF::f, read
 * and rewritten for a coat over an opaque base).
 *
 * There are no positions: between the coat (z = thickness) and the base
 * (z = 0) the walk only alternates, and a segment in direction w loses
 * exp(-tau / |cos w|) per channel (Beer-Lambert, tau = sigma * thickness).
 *
 * f(wo, wi) = f_coat(wo, wi) (the coat's reflection, exact)
 *           + one walk from wo into the coat that at every base vertex
 *             connects to wi through the coat in two ways, combined by the
 *             power heuristic (Veach 1997, sec. 9.2.4):
 *               A: a direction wx sampled from wi through the coat ("next
 *                  event"), value f_base * Tr * f_coat(wx, wi) |cos wx| / pA;
 *               B: the base's own sample w, then f_coat(-w, wi).
 * A smooth coat has only A (its exit is a delta: factor (1 - F) / eta^2, the
 * solid-angle compression of Snell's law), a delta base only B.
 *
 * The walk is unbounded: Russian roulette after RR_MIN_DEPTH events once the
 * throughput is below RR_THRESHOLD (pbrt-v4's rule), and only a hard cap on
 * the number of events against a light trap (smooth coat over a mirror at
 * total internal reflection), which no test configuration reaches.
 */
#include <math.h>
#include <string.h>

#include "ref.h"

/* Russian roulette: from this many base vertices on ... */
#define RR_MIN_DEPTH 3
/* ... when the largest channel of the throughput is below this. */
#define RR_THRESHOLD 0.25
/* Hard cap of base vertices per walk (a trapped walk only; see above). */
#define MAX_VERTICES 100000
/* Largest float below 1: uniform numbers for mtl_bsdf_sample must be < 1,
 * and a double just below 1 rounds to 1.0f. */
#define FLOAT_BELOW_ONE 0.99999994f

typedef struct path {
    double beta[3];
    ref_vec w; /* direction of travel inside the coat */
} path;

/* The connection to wi through the coat (strategy A), fixed per walk. */
typedef struct exit_link {
    int ok, delta;
    ref_vec wx;    /* direction inside the coat, pointing down (wx.z < 0) */
    double factor; /* f_coat(wx, wi) |cos wx| / pA, or the delta's (1 - F) / eta^2 */
    double pdf;    /* pA, the density of wx sampled from wi */
} exit_link;

static void rand3(ref_rng *r, double u[3])
{
    for (int i = 0; i < 3; i++) u[i] = ref_rng_next(r);
}

static void rand3f(ref_rng *r, float u[3])
{
    for (int i = 0; i < 3; i++) u[i] = fminf((float)ref_rng_next(r), FLOAT_BELOW_ONE);
}

static double max3(const double v[3]) { return fmax(v[0], fmax(v[1], v[2])); }

static ref_vec neg(ref_vec v) { return (ref_vec){-v.x, -v.y, -v.z}; }

/* Power heuristic with exponent 2 (Veach 1997, eq. 9.13). */
static double power_heuristic(double pa, double pb)
{
    double a = pa * pa, b = pb * pb;
    return a + b > 0 ? a / (a + b) : 0;
}

/* Beer-Lambert along one crossing of the coat in direction w. */
static void transmit(const ref_stack *s, ref_vec w, double beta[3])
{
    double mu = fabs(w.z);
    for (int c = 0; c < 3; c++)
        if (s->tau[c] > 0) beta[c] *= mu > 0 ? exp(-s->tau[c] / mu) : 0.0;
}

static double transmittance(const ref_stack *s, ref_vec w, int c)
{
    double mu = fabs(w.z);
    if (s->tau[c] <= 0) return 1.0;
    return mu > 0 ? exp(-s->tau[c] / mu) : 0.0;
}

/* Base value for (wo, wi) into f[0..2]; returns the base's pdf. */
static double base_eval(const ref_stack *s, ref_vec wo, ref_vec wi, double f[3])
{
    mtl_bsdf_eval_result r;
    mtl_bsdf_eval(&s->base, ref_to_mtl(wo), ref_to_mtl(wi), &r);
    f[0] = r.value.r;
    f[1] = r.value.g;
    f[2] = r.value.b;
    return r.pdf;
}

/* A base sample from wo; weight = value |cos| / pdf into w[0..2]. Returns 0
 * when nothing was sampled or the weight is not finite. */
static int base_sample(const ref_stack *s, ref_vec wo, ref_rng *rng, mtl_bsdf_sample_result *r,
                       double w[3])
{
    float u[3];
    rand3f(rng, u);
    if (!mtl_bsdf_sample(&s->base, ref_to_mtl(wo), u, r) || !(r->pdf > 0)) return 0;
    double k = fabs((double)r->wi.z) / r->pdf;
    w[0] = r->value.r * k;
    w[1] = r->value.g * k;
    w[2] = r->value.b * k;
    return isfinite(w[0] + w[1] + w[2]);
}

int ref_stack_init(ref_stack *s, const ref_stack_params *p, const mtl_block *base)
{
    memset(s, 0, sizeof *s);
    if (ref_interface_init(&s->coat, p->coat_alpha, p->coat_eta, !p->single_scattering))
        return -1;
    for (int c = 0; c < 3; c++) {
        if (!(p->coat_tau[c] >= 0)) return -1;
        s->tau[c] = p->coat_tau[c];
    }
    mtl_shading_point sp = ref_shading_point();
    s->base_black = mtl_bsdf_setup(&s->base, base, &sp, NULL) == 0;
    return 0;
}

/* Strategy A's direction for this walk: a refraction of wi into the coat. */
static exit_link exit_setup(const ref_stack *s, ref_vec wi, ref_rng *rng)
{
    exit_link e = {0};
    const ref_interface *c = &s->coat;
    if (c->smooth) {
        double eta = c->eta, cos_i = wi.z, sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
        if (sin2_t >= 1.0) return e;
        double k = 1.0 / eta;
        e.wx = (ref_vec){-wi.x * k, -wi.y * k, -sqrt(1.0 - sin2_t)};
        e.factor = (1.0 - ref_fresnel(cos_i, eta)) / (eta * eta);
        e.ok = e.delta = 1;
        return e;
    }
    double u[3];
    ref_sample xs;
    rand3(rng, u);
    if (!ref_interface_sample(c, wi, u, &xs) || xs.wi.z >= 0) return e;
    e.wx = xs.wi;
    e.pdf = xs.pdf;
    e.factor = ref_interface_eval(c, xs.wi, wi, NULL) * fabs(xs.wi.z) / xs.pdf;
    e.ok = e.factor > 0 && isfinite(e.factor);
    return e;
}

/* Strategy A at the base vertex (the walk arrives travelling p->w). */
static void connect_exit(const ref_stack *s, const path *p, const exit_link *e, double out[3])
{
    if (!e->ok) return;
    double fb[3], pb = base_eval(s, neg(p->w), neg(e->wx), fb);
    double wt = e->delta ? 1.0 : power_heuristic(e->pdf, pb);
    for (int c = 0; c < 3; c++)
        out[c] += p->beta[c] * fb[c] * transmittance(s, e->wx, c) * e->factor * wt;
}

/* Strategy B after a base sample w (throughput p->beta already carries the
 * base weight and the way up). */
static void connect_sampled(const ref_stack *s, const path *p, ref_vec wi,
                            const mtl_bsdf_sample_result *bs, double out[3])
{
    if (s->coat.smooth) return;
    double f = ref_interface_eval(&s->coat, neg(p->w), wi, NULL);
    if (!(f > 0)) return;
    double wt = 1.0;
    if (!(bs->flags & MTL_BSDF_SPECULAR)) {
        double pa;
        (void)ref_interface_eval(&s->coat, wi, neg(p->w), &pa);
        wt = power_heuristic(bs->pdf, pa);
    }
    for (int c = 0; c < 3; c++) out[c] += p->beta[c] * f * wt;
}

/* Russian roulette (pbrt-v4 LayeredBxDF): returns 0 when the walk ends. */
static int roulette(double beta[3], int depth, ref_rng *rng)
{
    double m = max3(beta);
    if (depth < RR_MIN_DEPTH || m >= RR_THRESHOLD) return 1;
    double q = fmax(0.0, 1.0 - m);
    if (ref_rng_next(rng) < q) return 0;
    for (int c = 0; c < 3; c++) beta[c] /= 1.0 - q;
    return 1;
}

/* The way into the coat from wo for the f estimate: forced refraction for a
 * smooth coat (weight 1 - F), else the coat's sample kept if it transmits. */
static int enter(const ref_stack *s, ref_vec wo, ref_rng *rng, path *p)
{
    const ref_interface *c = &s->coat;
    double u[3];
    ref_sample es;
    if (c->smooth) {
        double eta = c->eta, sin2_t = (1.0 - wo.z * wo.z) / (eta * eta);
        double t = 1.0 - ref_fresnel(wo.z, eta);
        p->w = (ref_vec){-wo.x / eta, -wo.y / eta, -sqrt(fmax(0.0, 1.0 - sin2_t))};
        p->beta[0] = p->beta[1] = p->beta[2] = t;
        return t > 0;
    }
    rand3(rng, u);
    if (!ref_interface_sample(c, wo, u, &es) || es.wi.z >= 0) return 0;
    p->w = es.wi;
    p->beta[0] = p->beta[1] = p->beta[2] = es.weight;
    return 1;
}

/* Reflection back down off the coat from inside; 0 when the walk leaves
 * (through the top: counted by the connections) or fails. */
static int bounce_coat(const ref_stack *s, path *p, ref_vec up, ref_rng *rng)
{
    double u[3];
    ref_sample cs;
    rand3(rng, u);
    if (!ref_interface_sample(&s->coat, neg(up), u, &cs) || cs.wi.z >= 0) return 0;
    for (int c = 0; c < 3; c++) p->beta[c] *= cs.weight;
    p->w = cs.wi;
    return 1;
}

void ref_stack_eval(const ref_stack *s, ref_vec wo, ref_vec wi, ref_rng *rng, double out[3])
{
    out[0] = out[1] = out[2] = 0;
    if (!(wo.z > 0) || !(wi.z > 0)) return;
    out[0] = out[1] = out[2] = ref_interface_eval(&s->coat, wo, wi, NULL);
    path p;
    if (s->base_black || !enter(s, wo, rng, &p)) return;
    exit_link e = exit_setup(s, wi, rng);
    for (int depth = 0; depth < MAX_VERTICES; depth++) {
        transmit(s, p.w, p.beta);
        connect_exit(s, &p, &e, out);
        mtl_bsdf_sample_result bs;
        double bw[3];
        if (!base_sample(s, neg(p.w), rng, &bs, bw) || bs.wi.z <= 0) return;
        ref_vec up = ref_from_mtl(bs.wi);
        for (int c = 0; c < 3; c++) p.beta[c] *= bw[c];
        transmit(s, up, p.beta);
        p.w = up;
        connect_sampled(s, &p, wi, &bs, out);
        if (!bounce_coat(s, &p, up, rng) || !roulette(p.beta, depth, rng)) return;
    }
}

/* The sampling walk after it entered the coat (p->w: travelling down);
 * out gets the exit when it leaves through the top. */
static void sample_walk(const ref_stack *s, path *p, ref_rng *rng, ref_stack_exit *out)
{
    for (int depth = 0; depth < MAX_VERTICES; depth++) {
        transmit(s, p->w, p->beta);
        mtl_bsdf_sample_result bs;
        double bw[3], u[3];
        if (s->base_black || !base_sample(s, neg(p->w), rng, &bs, bw) || bs.wi.z <= 0) return;
        ref_vec up = ref_from_mtl(bs.wi);
        for (int c = 0; c < 3; c++) p->beta[c] *= bw[c];
        transmit(s, up, p->beta);
        ref_sample cs;
        rand3(rng, u);
        if (!ref_interface_sample(&s->coat, neg(up), u, &cs)) return;
        for (int c = 0; c < 3; c++) p->beta[c] *= cs.weight;
        if (cs.wi.z > 0) {
            out->ok = 1;
            out->wi = cs.wi;
            memcpy(out->weight, p->beta, sizeof p->beta);
            out->vertices = depth + 1;
            return;
        }
        p->w = cs.wi;
        if (!roulette(p->beta, depth, rng)) return;
    }
}

void ref_stack_sample(const ref_stack *s, ref_vec wo, ref_rng *rng, ref_stack_exit *out)
{
    memset(out, 0, sizeof *out);
    if (!(wo.z > 0)) return;
    double u[3];
    ref_sample cs;
    rand3(rng, u);
    if (!ref_interface_sample(&s->coat, wo, u, &cs)) return;
    if (cs.wi.z > 0) {
        out->ok = 1;
        out->wi = cs.wi;
        out->weight[0] = out->weight[1] = out->weight[2] = cs.weight;
        out->delta = cs.delta;
        return;
    }
    path p = {.beta = {cs.weight, cs.weight, cs.weight}, .w = cs.wi};
    sample_walk(s, &p, rng, out);
}

void ref_stack_albedo_sample(const ref_stack *s, ref_vec wo, ref_rng *rng, double out[3])
{
    ref_stack_exit e;
    ref_stack_sample(s, wo, rng, &e);
    memcpy(out, e.weight, sizeof e.weight);
}

/* The density of the coat's sampler producing wi from w (either side), 0
 * where its f is 0 (the sampler rejects those directions). */
static double coat_density(const ref_stack *s, ref_vec w, ref_vec wi)
{
    double pdf;
    return ref_interface_eval(&s->coat, w, wi, &pdf) > 0 ? pdf : 0.0;
}

/* The smooth coat's one-vertex exit density at wi, exactly: refraction in
 * with probability 1 - F(wo), the base's density of the direction up that
 * refracts to wi, refraction out with probability 1 - F, and Snell's
 * compression of solid angle d(omega_in) / d(omega_out) = |cos wi| /
 * (eta^2 |cos up|) (the mirror image of exit_setup's factor). */
static double smooth_pdf(const ref_stack *s, ref_vec wo, ref_vec wi)
{
    double eta = s->coat.eta;
    double sin2_o = (1.0 - wo.z * wo.z) / (eta * eta), sin2_i = (1.0 - wi.z * wi.z) / (eta * eta);
    if (sin2_o >= 1.0 || sin2_i >= 1.0) return 0.0;
    ref_vec down = {-wo.x / eta, -wo.y / eta, -sqrt(1.0 - sin2_o)};
    ref_vec up = {wi.x / eta, wi.y / eta, sqrt(1.0 - sin2_i)};
    double p_in = 1.0 - ref_fresnel(wo.z, eta), p_out = 1.0 - ref_fresnel(-up.z, eta);
    float pb = mtl_bsdf_pdf(&s->base, ref_to_mtl(neg(down)), ref_to_mtl(up));
    double p = p_in * (double)pb * p_out * wi.z / (eta * eta * up.z);
    return p > 0 && isfinite(p) ? p : 0.0;
}

double ref_stack_pdf(const ref_stack *s, ref_vec wo, ref_vec wi, ref_rng *rng)
{
    if (!(wo.z > 0) || !(wi.z > 0)) return 0.0;
    if (s->base_black) return s->coat.smooth ? 0.0 : coat_density(s, wo, wi);
    if (s->coat.smooth) return smooth_pdf(s, wo, wi);
    double p = coat_density(s, wo, wi), u[3];
    ref_sample cs;
    mtl_bsdf_sample_result bs;
    double bw[3];
    rand3(rng, u);
    if (!ref_interface_sample(&s->coat, wo, u, &cs) || cs.wi.z >= 0) return p;
    if (!base_sample(s, neg(cs.wi), rng, &bs, bw) || bs.wi.z <= 0) return p;
    return p + coat_density(s, neg(ref_from_mtl(bs.wi)), wi);
}

ref_estimate ref_stack_albedo(const ref_stack *s, ref_vec wo, long n, uint64_t seed)
{
    ref_rng rng;
    ref_accum a = {0};
    ref_rng_seed(&rng, seed, 0xa1bed0);
    for (long i = 0; i < n; i++) {
        double v[3];
        ref_stack_albedo_sample(s, wo, &rng, v);
        ref_accum_add(&a, v);
    }
    return ref_accum_get(&a);
}

ref_estimate ref_stack_f(const ref_stack *s, ref_vec wo, ref_vec wi, long n, uint64_t seed)
{
    ref_rng rng;
    ref_accum a = {0};
    ref_rng_seed(&rng, seed, 0xf00f);
    for (long i = 0; i < n; i++) {
        double v[3];
        ref_stack_eval(s, wo, wi, &rng, v);
        ref_accum_add(&a, v);
    }
    return ref_accum_get(&a);
}
