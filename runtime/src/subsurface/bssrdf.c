/*
 * runtime/src/subsurface/bssrdf.c - the public BSSRDF of mtl/bssrdf.h: set-up
 * from a block's parameters, the level-of-detail blend to the Lambert
 * equivalent, profile evaluation and the probe-ray sampling structure
 * (REFERENCES.md sec. 11.3, "Projection and channels").
 */
#include <math.h>
#include <string.h>

#include "sss.h"
#include "../lobes/lobe.h"

void mtl_bssrdf_params_from_block(const mtl_params *p, mtl_bssrdf_params *out)
{
    memset(out, 0, sizeof *out);
    out->model = p->subsurfaceType;
    out->albedo = p->subsurfaceColor;
    out->dmfp = rgb_make(p->subsurfaceDmfp * p->subsurfaceDmfpColor.r,
                         p->subsurfaceDmfp * p->subsurfaceDmfpColor.g,
                         p->subsurfaceDmfp * p->subsurfaceDmfpColor.b);
    out->gain = p->subsurfaceGain;
    out->directionality = p->subsurfaceDirectionality;
    out->bleed = p->subsurfaceBleed;
    out->ior = p->subsurfaceIor;
}

float mtl_bssrdf_lod_weight(float dmfp, float footprint)
{
    if (!(footprint > 0) || footprint > 3.0e38f)
        return 1;
    if (!(dmfp > 0))
        return 0;
    double x = log2((double)dmfp / footprint);
    if (x <= -1) return 0;
    if (x >= 1) return 1;
    double t = (x + 1) / 2;
    return (float)(t * t * (3 - 2 * t));
}

/* The profile form a model uses: the dipoles their own, Burley and the walk
 * (its probe-ray fallback) Burley's. */
static int uses_burley(const mtl_bssrdf *b) { return b->model >= MTL_SSS_BURLEY; }

static float rgb_get(mtl_rgb c, int i) { return i == 0 ? c.r : (i == 1 ? c.g : c.b); }

/* One channel: clamp (A, l_d), choose Lambert when l_d is unusable, invert. */
static void setup_channel(mtl_bssrdf *b, int i, float A_in, float ld_in, float footprint,
                          const double *walk_column)
{
    mtl_bssrdf_channel *c = &b->ch[i];
    memset(c, 0, sizeof *c);
    c->albedo = clampf_nan(A_in, 0, MTL_BSSRDF_MAX_ALBEDO, 0);
    float ld = (ld_in >= MTL_BSSRDF_MIN_DMFP) ? fminf(ld_in, MTL_BSSRDF_MAX_DMFP) : 0;
    c->lod_weight = ld > 0 ? mtl_bssrdf_lod_weight(ld, footprint) : 0;
    if (!(c->albedo > 0) || !(c->lod_weight > 0))
        return;
    c->dmfp = ld;
    sss_setup_burley(c, c->albedo, ld);
    if (b->model == MTL_SSS_JENSEN)
        sss_setup_jensen(c, c->albedo, ld, b->ior);
    else if (b->model == MTL_SSS_DEON)
        sss_setup_deon(c, c->albedo, ld, b->ior);
    else if (b->model == MTL_SSS_PATH_TRACED) {
        double alpha = sss_walk_invert(walk_column, c->albedo, b->g);
        c->single_albedo = (float)alpha;
        c->sigma_t = (float)(1 / (ld * (1 - alpha * b->g))); /* sigma'_t = 1 / l_d */
    }
    c->rmax = (float)sss_rmax(c, uses_burley(b), MTL_BSSRDF_TAIL);
    b->active |= 1u << i;
    b->nactive++;
    b->rmax = fmaxf(b->rmax, c->rmax);
}

int mtl_bssrdf_setup(mtl_bssrdf *b, const mtl_bssrdf_params *p, float footprint)
{
    memset(b, 0, sizeof *b);
    b->model = (p->model >= MTL_SSS_JENSEN && p->model <= MTL_SSS_PATH_TRACED) ? p->model
                                                                               : MTL_SSS_BURLEY;
    b->gain = clampf_nan(p->gain, 0, 1, 0);
    b->g = clampf_nan(p->directionality, -MTL_BSSRDF_MAX_G, MTL_BSSRDF_MAX_G, 0);
    b->bleed = clampf_nan(p->bleed, 0, 1, 0);
    b->beta = b->bleed > 0 ? 1 + 2 / b->bleed : 0;
    b->ior = p->ior == 0 ? 1 : clampf_nan(p->ior, 1, 3, 1);
    if (!(b->gain > 0))
        return 0;
    double col[SSS_TABLE_NX];
    if (b->model == MTL_SSS_PATH_TRACED)
        sss_walk_column(b->g, b->bleed, col); /* shared by the channels */
    for (int i = 0; i < 3; i++)
        setup_channel(b, i, rgb_get(p->albedo, i), rgb_get(p->dmfp, i), footprint, col);
    return b->nactive;
}

int mtl_bssrdf_setup_from(mtl_bssrdf *b, const mtl_bssrdf *prepared, float footprint)
{
    *b = *prepared;
    b->active = 0, b->nactive = 0, b->rmax = 0;
    for (int i = 0; i < 3; i++) {
        mtl_bssrdf_channel *c = &b->ch[i];
        if (!(prepared->active & (1u << i)))
            continue;
        float w = mtl_bssrdf_lod_weight(c->dmfp, footprint);
        if (!(w > 0)) { /* what setup_channel leaves of a Lambert channel */
            float albedo = c->albedo;
            memset(c, 0, sizeof *c);
            c->albedo = albedo;
            continue;
        }
        c->lod_weight = w;
        b->active |= 1u << i;
        b->nactive++;
        b->rmax = fmaxf(b->rmax, c->rmax);
    }
    return b->nactive;
}

int mtl_bssrdf_setup_medium(mtl_bssrdf *b, const float sigma_t[3], const float alpha[3], float g,
                            float bleed)
{
    memset(b, 0, sizeof *b);
    b->model = MTL_SSS_PATH_TRACED;
    b->gain = 1;
    b->g = clampf_nan(g, -MTL_BSSRDF_MAX_G, MTL_BSSRDF_MAX_G, 0);
    b->bleed = clampf_nan(bleed, 0, 1, 0);
    b->beta = b->bleed > 0 ? 1 + 2 / b->bleed : 0;
    b->ior = 1;
    for (int i = 0; i < 3; i++) {
        mtl_bssrdf_channel *c = &b->ch[i];
        float st = sanitize_nonneg(sigma_t[i]), a = clampf_nan(alpha[i], 0, 1, 0);
        if (!(st > 0) || !(a > 0))
            continue;
        c->sigma_t = st, c->single_albedo = a, c->lod_weight = 1;
        c->albedo = (float)mtl_bssrdf_walk_albedo(a, b->g, b->bleed);
        b->active |= 1u << i;
        b->nactive++;
    }
    return b->nactive;
}

/* Guard every float that leaves: finite and >= 0, else 0. */
static float out_value(double v) { return (v >= 0 && v <= 3.0e38) ? (float)v : 0; }

mtl_rgb mtl_bssrdf_profile(const mtl_bssrdf *b, float r)
{
    float v[3] = {0, 0, 0};
    for (int i = 0; i < 3; i++)
        if (b->active & (1u << i))
            v[i] = out_value(sss_profile(&b->ch[i], uses_burley(b), r));
    return rgb_make(v[0], v[1], v[2]);
}

mtl_rgb mtl_bssrdf_eval(const mtl_bssrdf *b, float r)
{
    mtl_rgb p = mtl_bssrdf_profile(b, r);
    return rgb_make(out_value((double)b->gain * b->ch[0].lod_weight * p.r),
                    out_value((double)b->gain * b->ch[1].lod_weight * p.g),
                    out_value((double)b->gain * b->ch[2].lod_weight * p.b));
}

mtl_rgb mtl_bssrdf_lambert_albedo(const mtl_bssrdf *b)
{
    float v[3];
    for (int i = 0; i < 3; i++)
        v[i] = b->gain * (1 - b->ch[i].lod_weight) * b->ch[i].albedo;
    return rgb_make(v[0], v[1], v[2]);
}

float mtl_bssrdf_sample_radius(const mtl_bssrdf *b, int c, float u)
{
    if (c < 0 || c > 2 || !(b->active & (1u << c)))
        return 0;
    return out_value(sss_sample_radius(&b->ch[c], uses_burley(b), u));
}

float mtl_bssrdf_radius_pdf(const mtl_bssrdf *b, int c, float r)
{
    if (c < 0 || c > 2 || !(b->active & (1u << c)))
        return 0;
    return out_value(sss_radius_pdf(&b->ch[c], uses_burley(b), r));
}

/* The index of the k-th set bit of `active` (k < popcount). */
static int nth_active(uint32_t active, int k)
{
    for (int i = 0; i < 3; i++)
        if ((active & (1u << i)) && k-- == 0)
            return i;
    return -1;
}

static float axis_of(vec3 v, int a) { return a == 0 ? v.x : (a == 1 ? v.y : v.z); }

int mtl_bssrdf_sample_probe(const mtl_bssrdf *b, const float u[4], mtl_bssrdf_probe *out)
{
    memset(out, 0, sizeof *out);
    if (b->nactive == 0 || !(b->rmax > 0))
        return 0;
    int axis = u[0] < 0.5f ? 2 : (u[0] < 0.75f ? 0 : 1);
    int k = (int)(clampf_nan(u[1], 0, 1, 0) * (float)b->nactive);
    int c = nth_active(b->active, k < b->nactive ? k : b->nactive - 1);
    float r = mtl_bssrdf_sample_radius(b, c, u[2]);
    if (!(r < b->rmax))
        return 0;
    float s, co;
    sincos_turn(u[3], &s, &co);
    float half = sqrtf(fmaxf(0, b->rmax * b->rmax - r * r));
    float p0 = r * co, p1 = r * s; /* in the plane of the two other axes, in order */
    vec3 o = axis == 2 ? v3(p0, p1, half) : (axis == 0 ? v3(half, p0, p1) : v3(p0, half, p1));
    out->axis = axis, out->channel = c, out->r = r;
    out->origin = o;
    out->dir = axis == 2 ? v3(0, 0, -1) : (axis == 0 ? v3(-1, 0, 0) : v3(0, -1, 0));
    out->length = 2 * half;
    return 1;
}

float mtl_bssrdf_probe_pdf(const mtl_bssrdf *b, vec3 d, vec3 n)
{
    static const double p_axis[3] = {0.25, 0.25, 0.5};
    if (b->nactive == 0)
        return 0;
    double d2 = (double)d.x * d.x + (double)d.y * d.y + (double)d.z * d.z;
    if (!(d2 <= (double)b->rmax * b->rmax))
        return 0;
    double sum = 0;
    for (int i = 0; i < 3; i++) {
        if (!(b->active & (1u << i)))
            continue;
        const mtl_bssrdf_channel *c = &b->ch[i];
        /* the planar pdf is R / (its total): A for Burley, T(0) for a dipole */
        double total = uses_burley(b) ? c->albedo : sss_dipole_tail(c, 0);
        for (int a = 0; a < 3; a++) {
            double da = axis_of(d, a), ra = sqrt(fmax(0, d2 - da * da));
            double planar = sss_profile(c, uses_burley(b), ra) / total;
            sum += p_axis[a] * planar * fabs(axis_of(n, a)) / b->nactive;
        }
    }
    return out_value(sum);
}
