/*
 * runtime/src/preview/scene.c - geometry of the preview: ball, ground disc,
 * pinhole camera, contact-sheet layout. See scene.h.
 */
#include "scene.h"

#include <string.h>


/* The ball: centre (0, BALL_RADIUS, 0), resting on the ground. */
#define BALL_RADIUS 1.0f
/* The ground disc's radius: wide enough to fill the view under the ball, small
 * enough that the environment's horizon shows behind it. */
#define GROUND_RADIUS 8.0f
/* Edge of a checker square, scene units. */
#define CHECKER_SIZE 0.5f
/* Checker albedos: a mid grey and a darker one, so that the ground reads as
 * ground and never competes with the material under test. */
#define CHECKER_LIGHT 0.18f
#define CHECKER_DARK 0.10f
/* Camera: distance to the target, elevation, vertical field of view (the ball
 * fills about 70% of the frame height). */
#define CAMERA_DISTANCE 5.4f
#define CAMERA_ELEVATION_DEG 11.0f
#define CAMERA_FOV_DEG 30.0f
#define CAMERA_TARGET_Y 0.95f
/* Offset of a spawned ray's origin off the surface: scene units are the
 * ball's radius, and float positions near 1 carry ~1e-7 absolute error, so
 * 1e-4 clears self-intersection with a wide margin while staying invisible. */
#define RAY_EPSILON 1e-4f

static const float pi = 3.14159265358979f;

static uint32_t div_ceil(uint32_t a, uint32_t b) { return (a + b - 1) / b; }

/* Cells: try every column count and keep the one with the largest cell
 * side (min of width and height); ties go to fewer empty cells. */
void scene_layout(layout *l, uint32_t width, uint32_t height, uint32_t cells)
{
    uint32_t best_cols = 1, best_side = 0, best_empty = UINT32_MAX;
    if (cells == 0) cells = 1;
    for (uint32_t cols = 1; cols <= cells; cols++) {
        uint32_t rows = div_ceil(cells, cols);
        uint32_t cw = width / cols, ch = height / rows;
        uint32_t side = cw < ch ? cw : ch, empty = cols * rows - cells;
        if (side > best_side || (side == best_side && empty < best_empty))
            best_cols = cols, best_side = side, best_empty = empty;
    }
    l->width = width;
    l->height = height;
    l->cols = best_cols;
    l->rows = div_ceil(cells, best_cols);
    /* One ball fills the image; a sheet has square cells. */
    l->cell_w = cells == 1 ? width : (best_side ? best_side : 1);
    l->cell_h = cells == 1 ? height : l->cell_w;
    uint32_t used_w = l->cols * l->cell_w, used_h = l->rows * l->cell_h;
    l->origin_x = used_w < width ? (width - used_w) / 2 : 0;
    l->origin_y = used_h < height ? (height - used_h) / 2 : 0;
    l->cells_used = cells;
}

/* Look at (0, CAMERA_TARGET_Y, 0) from +z. A tall cell keeps the horizontal
 * field of view instead, so the ball always fits. */
void scene_camera(camera *c, float aspect)
{
    float el = CAMERA_ELEVATION_DEG * pi / 180.0f;
    vec3 target = vec3_make(0, CAMERA_TARGET_Y, 0);
    c->eye = vec3_add(target, vec3_make(0, CAMERA_DISTANCE * sinf(el), CAMERA_DISTANCE * cosf(el)));
    c->forward = vec3_normalize(vec3_sub(target, c->eye));
    vec3 right = vec3_normalize(vec3_cross(c->forward, vec3_make(0, 1, 0)));
    vec3 up = vec3_cross(right, c->forward);
    float tan_v = tanf(0.5f * CAMERA_FOV_DEG * pi / 180.0f);
    if (aspect < 1.0f) tan_v /= aspect;
    c->right = vec3_scale(right, tan_v * aspect);
    c->up = vec3_scale(up, tan_v);
}

int scene_cell_of(const layout *l, uint32_t x, uint32_t y, uint32_t *cx, uint32_t *cy)
{
    if (x < l->origin_x || y < l->origin_y) return -1;
    uint32_t col = (x - l->origin_x) / l->cell_w, row = (y - l->origin_y) / l->cell_h;
    if (col >= l->cols || row >= l->rows) return -1;
    uint32_t cell = row * l->cols + col;
    if (cell >= l->cells_used) return -1;
    *cx = x - l->origin_x - col * l->cell_w;
    *cy = y - l->origin_y - row * l->cell_h;
    return (int)cell;
}

ray scene_camera_ray(const scene *s, uint32_t cx, uint32_t cy, float jx, float jy)
{
    float sx = 2.0f * ((float)cx + jx) / (float)s->grid.cell_w - 1.0f;
    float sy = 1.0f - 2.0f * ((float)cy + jy) / (float)s->grid.cell_h;
    vec3 d = vec3_madd(vec3_madd(s->cam.forward, s->cam.right, sx), s->cam.up, sy);
    ray r = {s->cam.eye, vec3_normalize(d)};
    return r;
}

/* Ray-sphere by the half-b quadratic (pbrt-v4 sec. 6.2.2 uses the same form);
 * the nearer positive root wins. */
static int intersect_ball(const ray *r, float tmax, hit *h)
{
    vec3 oc = vec3_sub(r->origin, vec3_make(0, BALL_RADIUS, 0));
    float b = vec3_dot(oc, r->dir);
    float c = vec3_dot(oc, oc) - BALL_RADIUS * BALL_RADIUS;
    float disc = b * b - c;
    if (disc < 0) return 0;
    float sq = sqrtf(disc);
    float t = -b - sq;
    if (t <= 0) t = -b + sq;
    if (t <= 0 || t >= tmax) return 0;
    h->kind = HIT_BALL;
    h->t = t;
    h->point = vec3_madd(r->origin, r->dir, t);
    h->normal = vec3_normalize(vec3_sub(h->point, vec3_make(0, BALL_RADIUS, 0)));
    return 1;
}

static int intersect_ground(const ray *r, float tmax, hit *h)
{
    if (!(r->dir.y < 0 && r->origin.y > 0) && !(r->dir.y > 0 && r->origin.y < 0)) return 0;
    float t = -r->origin.y / r->dir.y;
    if (!(t > 0 && t < tmax)) return 0;
    vec3 p = vec3_madd(r->origin, r->dir, t);
    if (p.x * p.x + p.z * p.z > GROUND_RADIUS * GROUND_RADIUS) return 0;
    h->kind = HIT_GROUND;
    h->t = t;
    h->point = vec3_make(p.x, 0, p.z);
    h->normal = vec3_make(0, 1, 0);
    return 1;
}

hit scene_intersect(const scene *s, const ray *r, float tmax)
{
    hit h = {HIT_NONE, tmax, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0, 0};
    if (intersect_ball(r, h.t, &h)) tmax = h.t;
    if (s->has_ground) (void)intersect_ground(r, tmax, &h);
    return h;
}

hit scene_intersect_ball(const ray *r, float tmax)
{
    hit h = {HIT_NONE, tmax, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}, 0, 0};
    (void)intersect_ball(r, tmax, &h);
    return h;
}

int scene_ball_segment(vec3 org, vec3 dir, float tmax, hit out[2])
{
    /* In double, about the foot f of the centre on the line: a probe may start
     * far from the ball (its half-length is up to rmax, hundreds of units for
     * a long dipole tail), where b^2 - c would cancel in float. dir is
     * normalised again in double: in float |dir| is 1 within ~1e-7, which at
     * b = 300 puts the crossings 1e-4 inside the ball, deeper than the spawn
     * offset. The crossings are centre + f -+ sq dir, put on the sphere. */
    double dx = dir.x, dy = dir.y, dz = dir.z;
    double len = sqrt(dx * dx + dy * dy + dz * dz);
    if (!(len > 0)) return 0;
    dx /= len, dy /= len, dz /= len;
    double ox = org.x, oy = (double)org.y - BALL_RADIUS, oz = org.z;
    double b = ox * dx + oy * dy + oz * dz;
    double fx = ox - b * dx, fy = oy - b * dy, fz = oz - b * dz;
    double disc = (double)BALL_RADIUS * BALL_RADIUS - (fx * fx + fy * fy + fz * fz);
    if (!(disc > 0)) return 0; /* a tangent segment touches a set of area 0 */
    double sq = sqrt(disc);
    int n = 0;
    for (int i = 0; i < 2; i++) {
        double s = i == 0 ? -sq : sq, t = (s - b) / len;
        if (!(t >= 0 && t <= tmax)) continue;
        double px = fx + s * dx, py = fy + s * dy, pz = fz + s * dz;
        double r = sqrt(px * px + py * py + pz * pz);
        if (!(r > 0)) continue;
        px /= r, py /= r, pz /= r;
        hit *h = &out[n++];
        memset(h, 0, sizeof *h);
        h->kind = HIT_BALL;
        h->t = (float)t;
        h->normal = vec3_make((float)px, (float)py, (float)pz);
        h->point = vec3_make((float)(BALL_RADIUS * px), (float)(BALL_RADIUS * (1 + py)),
                             (float)(BALL_RADIUS * pz));
    }
    return n;
}

int scene_intersect_ground(const scene *s, const ray *r, float tmax, hit *h)
{
    return s->has_ground && intersect_ground(r, tmax, h);
}

void scene_shading_frame(hit *h)
{
    if (h->kind == HIT_GROUND) {
        h->tangent = vec3_make(1, 0, 0);
        h->u = h->point.x, h->v = h->point.z;
        return;
    }
    /* d/d(phi) of (sin theta cos phi, cos theta, -sin theta sin phi): (-z, 0, x)
     * up to the factor sin theta; zero at the poles (the BSDF then picks one). */
    vec3 n = h->normal;
    h->tangent = vec3_normalize(vec3_make(-n.z, 0, n.x));
    h->u = 0.5f + atan2f(-n.z, n.x) / (2.0f * pi);
    h->v = acosf(fmaxf(-1.0f, fminf(1.0f, n.y))) / pi;
}

mtl_rgb scene_ground_albedo(const hit *h)
{
    int ix = (int)floorf(h->point.x / CHECKER_SIZE), iz = (int)floorf(h->point.z / CHECKER_SIZE);
    float a = ((ix + iz) & 1) ? CHECKER_DARK : CHECKER_LIGHT;
    mtl_rgb c = {a, a, a};
    return c;
}

ray scene_spawn(const hit *h, vec3 dir)
{
    float side = vec3_dot(dir, h->normal) >= 0 ? RAY_EPSILON : -RAY_EPSILON;
    ray r = {vec3_madd(h->point, h->normal, side), dir};
    return r;
}
