/*
 * tests/statistical/stat_quad.c - the equal-area sphere grid and an adaptive
 * cubature over its cells. This is the test suite's own estimator: it shares
 * no code with the lobes (REFERENCES.md sec. 1.1, Mitsuba's SphericalDomain
 * cells; pbrt-v4's bsdfs_test integrates each cell by adaptive Simpson, here
 * a tensor Simpson rule is refined instead, globally adaptively).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "stat.h"

/* Cells per axis of the smallest and largest grid: 16 bands still resolve a
 * diffuse lobe's cosine; 64 x 128 keeps the cubature under a second for the
 * sharpest lobe of the grid. */
#define GRID_NZ_MIN 16
#define GRID_NZ_MAX 64

/* Seeded cells: a seed within this many cell radii of a cell's centre marks
 * it (a lobe peak spreads into the neighbours of the cell it sits in). */
#define SEED_RADII 1.5

/* Simpson's rule per axis: nodes at both ends and the middle, weights 1, 4, 1
 * (over 6). The end nodes are what makes the refinement see a jump anywhere
 * in a region (a Gauss rule has no node near the ends, so a discontinuity in
 * the outer tenth of a region - a microfacet horizon, a TIR edge - stays
 * invisible at every level). They sit NODE_INSET of the width inside, so that
 * no node is ever exactly on a cell edge such as the horizon z = 0. */
#define NODE_INSET 1e-5
static const double node_x[3] = {NODE_INSET, 0.5, 1.0 - NODE_INSET};
static const double node_w[3] = {1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0};

/* About n / per_cell cells, nz even, nphi = 2 nz. */
stat_grid stat_grid_for(long n, double per_cell)
{
    double cells = (double)n / (per_cell > 0 ? per_cell : 1.0);
    int nz = (int)floor(sqrt(cells / 2.0));
    nz = nz < GRID_NZ_MIN ? GRID_NZ_MIN : (nz > GRID_NZ_MAX ? GRID_NZ_MAX : nz);
    nz &= ~1;
    stat_grid g = {nz, 2 * nz};
    return g;
}

/* Band by z, sector by atan2; the direction is normalised in double first. */
int stat_grid_cell(const stat_grid *g, mtl_vec3 w)
{
    double x = w.x, y = w.y, z = w.z;
    double len = sqrt(x * x + y * y + z * z);
    if (!(len > 0) || !isfinite(len)) return -1;
    z /= len;
    int i = (int)floor((z + 1.0) * 0.5 * g->nz);
    i = i < 0 ? 0 : (i >= g->nz ? g->nz - 1 : i);
    double phi = atan2(y, x);
    if (phi < 0) phi += 2.0 * STAT_PI;
    int j = (int)floor(phi / (2.0 * STAT_PI) * g->nphi);
    j = j < 0 ? 0 : (j >= g->nphi ? g->nphi - 1 : j);
    return i * g->nphi + j;
}

/* A (theta, phi) rectangle. */
typedef struct rect {
    double t0, t1, p0, p1;
} rect;

/* Cell `cell` as a rectangle; theta grows as z falls, so band i's theta range
 * is [acos(z1), acos(z0)]. */
static rect cell_rect(const stat_grid *g, int cell)
{
    int i = cell / g->nphi, j = cell % g->nphi;
    double z0 = -1.0 + 2.0 * i / g->nz, z1 = -1.0 + 2.0 * (i + 1) / g->nz;
    rect r = {acos(fmin(1.0, z1)), acos(fmax(-1.0, z0)), 2.0 * STAT_PI * j / g->nphi,
              2.0 * STAT_PI * (j + 1) / g->nphi};
    return r;
}

/* Tensor rule on r: sum of w_a w_b sin(theta) f (theta, phi) times the widths
 * (the area element of the sphere is sin(theta) dtheta dphi). */
static void rect_rule(stat_quad *q, rect r, double *out)
{
    double wt_ = r.t1 - r.t0, wp = r.p1 - r.p0;
    memset(out, 0, sizeof(double) * (size_t)q->nch);
    for (int a = 0; a < 3; a++) {
        double t = r.t0 + wt_ * node_x[a], st = sin(t), ct = cos(t);
        for (int b = 0; b < 3; b++) {
            double p = r.p0 + wp * node_x[b], v[STAT_MAX_CH] = {0};
            mtl_vec3 w = {(float)(st * cos(p)), (float)(st * sin(p)), (float)ct};
            q->f(q->ctx, w, v);
            double wt = node_w[a] * node_w[b] * st * wt_ * wp;
            for (int c = 0; c < q->nch; c++) out[c] += wt * v[c];
        }
    }
    q->evals += 9;
}

/* The two halves of r along theta (axis 0) or phi (axis 1), integrated;
 * sum = their total. */
static void split2(stat_quad *q, rect r, int axis, rect kid[2], double val[2][STAT_MAX_CH],
                   double *sum)
{
    kid[0] = kid[1] = r;
    if (axis == 0) kid[0].t1 = kid[1].t0 = 0.5 * (r.t0 + r.t1);
    else kid[0].p1 = kid[1].p0 = 0.5 * (r.p0 + r.p1);
    for (int k = 0; k < 2; k++) rect_rule(q, kid[k], val[k]);
    for (int c = 0; c < q->nch; c++) sum[c] = val[0][c] + val[1][c];
}

/* The axis along which r is longer on the sphere (phi lengths shrink by
 * sin(theta)): forced splits of a seeded cell, where the integrand is still
 * flat, alternate so that both axes get resolved. */
static int longer_axis(rect r)
{
    double s = sin(0.5 * (r.t0 + r.t1));
    return (r.t1 - r.t0) >= (r.p1 - r.p0) * s ? 0 : 1;
}

/* A region of a cell, already split in two along its better axis. */
struct stat_region {
    rect kid[2];
    double val[2][STAT_MAX_CH]; /* the halves' integrals; their sum is the estimate */
    double err;                 /* |halves - whole| on the worse of the two axes */
    int depth;
};
typedef struct stat_region region;

/* Split r in two along theta and along phi: the axis whose halves change the
 * estimate more is the one the integrand varies along (near a pole only theta
 * matters, so a peak there costs a 1-D refinement); when neither changes it,
 * the longer axis. The error estimate is the larger change of the two. */
static void make_region(stat_quad *q, rect r, const double *whole, int depth, region *out)
{
    rect kid[2][2];
    double val[2][2][STAT_MAX_CH], sum[2][STAT_MAX_CH], d[2] = {0, 0};
    for (int axis = 0; axis < 2; axis++) {
        split2(q, r, axis, kid[axis], val[axis], sum[axis]);
        for (int c = 0; c < q->nch; c++) d[axis] = fmax(d[axis], fabs(sum[axis][c] - whole[c]));
    }
    int axis = d[0] > d[1] ? 0 : (d[1] > d[0] ? 1 : longer_axis(r));
    memcpy(out->kid, kid[axis], sizeof out->kid);
    memcpy(out->val, val[axis], sizeof out->val);
    out->err = fmax(d[0], d[1]);
    out->depth = depth;
}

/* Max-heap of regions by priority: forced (shallower than min_depth) first,
 * then by error. */
typedef struct heap {
    region *r;
    int n, cap, min_depth;
} heap;

static double priority(const heap *h, const region *r)
{
    return r->depth < h->min_depth ? HUGE_VAL : r->err;
}

static void heap_swap(heap *h, int a, int b)
{
    region t = h->r[a];
    h->r[a] = h->r[b];
    h->r[b] = t;
}

static void heap_push(heap *h, const region *r)
{
    int i = h->n++;
    h->r[i] = *r;
    while (i > 0 && priority(h, &h->r[(i - 1) / 2]) < priority(h, &h->r[i])) {
        heap_swap(h, i, (i - 1) / 2);
        i = (i - 1) / 2;
    }
}

static region heap_pop(heap *h)
{
    region top = h->r[0];
    h->r[0] = h->r[--h->n];
    for (int i = 0;;) {
        int l = 2 * i + 1, r = l + 1, m = i;
        if (l < h->n && priority(h, &h->r[l]) > priority(h, &h->r[m])) m = l;
        if (r < h->n && priority(h, &h->r[r]) > priority(h, &h->r[m])) m = r;
        if (m == i) break;
        heap_swap(h, i, m);
        i = m;
    }
    return top;
}

/* Sum of the estimates (out) and of the errors of every region in h. */
static double heap_total(const stat_quad *q, const heap *h, double *out)
{
    double err = 0;
    for (int i = 0; i < h->n; i++) {
        for (int c = 0; c < q->nch; c++) out[c] += h->r[i].val[0][c] + h->r[i].val[1][c];
        err += h->r[i].err;
    }
    return err;
}

/* Whether the refinement may stop: forced splits done and the total error
 * below tol_rel |I| + tol_abs (I: the running estimate). */
static int converged(const stat_quad *q, const heap *h, const double *est, double err)
{
    if (priority(h, &h->r[0]) == HUGE_VAL) return 0;
    double scale = 0;
    for (int c = 0; c < q->nch; c++) scale = fmax(scale, fabs(est[c]));
    return err <= q->tol_rel * scale + q->tol_abs;
}

/* est += sign * (region's estimate). */
static void account(const stat_quad *q, double *est, const region *r, double sign)
{
    for (int c = 0; c < q->nch; c++) est[c] += sign * (r->val[0][c] + r->val[1][c]);
}

/* Out of room or evaluations for this cell. */
static int exhausted(const stat_quad *q, const heap *h, long start)
{
    return h->n + 2 > h->cap || (q->cell_budget > 0 && q->evals - start > q->cell_budget) ||
           (q->budget > 0 && q->evals > q->budget);
}

/* Globally adaptive refinement of one cell (QUADPACK qag-style): always split
 * the region with the largest error, so that float noise in the integrand,
 * which no tolerance can beat, only spends the budget where it matters.
 * Regions at max_depth are frozen into done / done_err. */
static void refine(stat_quad *q, heap *h, double *done, double *done_err)
{
    long start = q->evals;
    double err = h->r[0].err, est[STAT_MAX_CH] = {0};
    account(q, est, &h->r[0], 1);
    while (h->n > 0 && !converged(q, h, est, err)) {
        if (exhausted(q, h, start)) {
            q->budget_hit = 1;
            return;
        }
        region top = heap_pop(h);
        err -= top.err;
        account(q, est, &top, -1);
        if (top.depth >= q->max_depth) {
            for (int c = 0; c < q->nch; c++) done[c] += top.val[0][c] + top.val[1][c];
            *done_err += top.err;
            continue;
        }
        for (int k = 0; k < 2; k++) {
            region kid;
            make_region(q, top.kid[k], top.val[k], top.depth + 1, &kid);
            heap_push(h, &kid);
            err += kid.err;
            account(q, est, &kid, 1);
        }
    }
}

/* Regions one cell may hold: the evaluation budget allows this many splits
 * (36 evaluations each), or a fixed cap without a budget. */
#define REGIONS_NO_BUDGET 65536

static int ensure_heap(stat_quad *q)
{
    int cap = q->cell_budget > 0 ? (int)(q->cell_budget / 36) + 64 : REGIONS_NO_BUDGET;
    if (q->regions && q->regions_cap >= cap) return 0;
    free(q->regions);
    q->regions = malloc(sizeof(region) * (size_t)cap);
    q->regions_cap = q->regions ? cap : 0;
    return q->regions ? 0 : -1;
}

/* Free the region heap; q can be used again (it is reallocated). */
void stat_quad_release(stat_quad *q)
{
    free(q->regions);
    q->regions = NULL;
    q->regions_cap = 0;
}

/* A seed within SEED_RADII cell radii of the cell centre. */
static int cell_seeded(const stat_quad *q, rect r)
{
    double tc = 0.5 * (r.t0 + r.t1), pc = 0.5 * (r.p0 + r.p1);
    double smax = (r.t0 <= 0.5 * STAT_PI && r.t1 >= 0.5 * STAT_PI)
                      ? 1.0 : fmax(sin(r.t0), sin(r.t1));
    double dt = r.t1 - r.t0, dp = (r.p1 - r.p0) * smax;
    double radius = 0.5 * sqrt(dt * dt + dp * dp);
    mtl_vec3 c = {(float)(sin(tc) * cos(pc)), (float)(sin(tc) * sin(pc)), (float)cos(tc)};
    for (int s = 0; s < q->nseeds; s++)
        if (stat_angle(c, q->seeds[s]) <= SEED_RADII * radius) return 1;
    return 0;
}

/* One cell: the root region, seeding, then globally adaptive refinement. */
void stat_quad_cell(stat_quad *q, const stat_grid *g, int cell, int min_depth, double *out,
                    double *err)
{
    rect r = cell_rect(g, cell);
    double whole[STAT_MAX_CH], done_err = 0;
    memset(out, 0, sizeof(double) * (size_t)q->nch);
    *err = 0;
    if (ensure_heap(q) != 0) {
        q->budget_hit = 1;
        return;
    }
    rect_rule(q, r, whole);
    if (q->seed_depth > min_depth && q->nseeds > 0 && cell_seeded(q, r))
        min_depth = q->seed_depth;
    heap h = {q->regions, 0, q->regions_cap, min_depth};
    region root;
    make_region(q, r, whole, 0, &root);
    heap_push(&h, &root);
    refine(q, &h, out, &done_err);
    *err = heap_total(q, &h, out) + done_err;
}

/* Sum of every cell of g. */
void stat_quad_sphere(stat_quad *q, const stat_grid *g, double *out, double *err)
{
    memset(out, 0, sizeof(double) * (size_t)q->nch);
    *err = 0;
    for (int cell = 0; cell < g->nz * g->nphi; cell++) {
        double v[STAT_MAX_CH], e;
        stat_quad_cell(q, g, cell, 0, v, &e);
        for (int c = 0; c < q->nch; c++) out[c] += v[c];
        *err += e;
    }
}
