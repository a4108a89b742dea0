/*
 * tests/statistical/stat_quad.c - the equal-area sphere grid and an adaptive
 * cubature over its cells. This is the test suite's own estimator: it shares
 * no code with the lobes (REFERENCES.md sec. 1.1, Mitsuba's SphericalDomain
 * cells; pbrt-v4's bsdfs_test integrates each cell by adaptive Simpson, here
 * a tensor Gauss-Legendre rule is refined instead).
 */
#include <math.h>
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

/* 3-point Gauss-Legendre on [-1, 1] (exact to degree 5). */
static const double gl_x[3] = {-0.7745966692414833770, 0.0, 0.7745966692414833770};
static const double gl_w[3] = {0.5555555555555555556, 0.8888888888888888889,
                               0.5555555555555555556};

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

/* Tensor rule on r: sum of w_a w_b sin(theta) f (theta, phi) times the half
 * widths (the area element of the sphere is sin(theta) dtheta dphi). */
static void rect_gl(stat_quad *q, rect r, double *out)
{
    double ht = 0.5 * (r.t1 - r.t0), mt = 0.5 * (r.t1 + r.t0);
    double hp = 0.5 * (r.p1 - r.p0), mp = 0.5 * (r.p1 + r.p0);
    memset(out, 0, sizeof(double) * (size_t)q->nch);
    for (int a = 0; a < 3; a++) {
        double t = mt + ht * gl_x[a], st = sin(t), ct = cos(t);
        for (int b = 0; b < 3; b++) {
            double p = mp + hp * gl_x[b], v[STAT_MAX_CH] = {0};
            mtl_vec3 w = {(float)(st * cos(p)), (float)(st * sin(p)), (float)ct};
            q->f(q->ctx, w, v);
            double wt = gl_w[a] * gl_w[b] * st * ht * hp;
            for (int c = 0; c < q->nch; c++) out[c] += wt * v[c];
        }
    }
    q->evals += 9;
}

/* The four halves-by-halves children of r, integrated; fine = their sum. */
static void split4(stat_quad *q, rect r, rect kid[4], double val[4][STAT_MAX_CH],
                   double *fine)
{
    double tm = 0.5 * (r.t0 + r.t1), pm = 0.5 * (r.p0 + r.p1);
    kid[0] = (rect){r.t0, tm, r.p0, pm};
    kid[1] = (rect){tm, r.t1, r.p0, pm};
    kid[2] = (rect){r.t0, tm, pm, r.p1};
    kid[3] = (rect){tm, r.t1, pm, r.p1};
    memset(fine, 0, sizeof(double) * STAT_MAX_CH);
    for (int k = 0; k < 4; k++) {
        rect_gl(q, kid[k], val[k]);
        for (int c = 0; c < q->nch; c++) fine[c] += val[k][c];
    }
}

/* Recursive refinement state shared by one cell's recursion. */
typedef struct adapt_ctx {
    stat_quad *q;
    int min_depth;
    double *out, *err;
} adapt_ctx;

/* Accept the four children's sum when it agrees with the parent's estimate
 * within tol (per channel) below min_depth, else recurse with tol / 2 each
 * (the accepted fine value is much more accurate than the difference says). */
static void adapt(adapt_ctx *a, rect r, const double *coarse, const double *tol, int depth)
{
    stat_quad *q = a->q;
    rect kid[4];
    double val[4][STAT_MAX_CH], fine[STAT_MAX_CH];
    split4(q, r, kid, val, fine);
    int ok = depth >= a->min_depth;
    for (int c = 0; c < q->nch && ok; c++) ok = fabs(fine[c] - coarse[c]) <= tol[c];
    int stop = ok || depth >= q->max_depth || (q->budget > 0 && q->evals > q->budget);
    if (stop) {
        if (!ok && depth < q->max_depth && depth >= a->min_depth) q->budget_hit = 1;
        for (int c = 0; c < q->nch; c++) a->out[c] += fine[c];
        *a->err += fabs(fine[0] - coarse[0]);
        return;
    }
    double half[STAT_MAX_CH];
    for (int c = 0; c < q->nch; c++) half[c] = 0.5 * tol[c];
    for (int k = 0; k < 4; k++) adapt(a, kid[k], val[k], half, depth + 1);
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

/* tol(I) = tol_sqrt sqrt|I| + tol_rel |I| + tol_abs. */
static double tolerance(const stat_quad *q, double v)
{
    return q->tol_sqrt * sqrt(fabs(v)) + q->tol_rel * fabs(v) + q->tol_abs;
}

void stat_quad_cell(stat_quad *q, const stat_grid *g, int cell, int min_depth, double *out,
                    double *err)
{
    rect r = cell_rect(g, cell);
    double coarse[STAT_MAX_CH], tol[STAT_MAX_CH];
    rect_gl(q, r, coarse);
    if (q->seed_depth > min_depth && q->nseeds > 0 && cell_seeded(q, r))
        min_depth = q->seed_depth;
    for (int c = 0; c < q->nch; c++) tol[c] = tolerance(q, coarse[c]);
    memset(out, 0, sizeof(double) * (size_t)q->nch);
    *err = 0;
    adapt_ctx a = {q, min_depth, out, err};
    adapt(&a, r, coarse, tol, 0);
}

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
