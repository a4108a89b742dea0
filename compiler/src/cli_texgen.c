/*
 * compiler/src/cli_texgen.c - `mtl texgen KIND -o OUT [--size N] [--seed S]`:
 * the project's procedural textures, so that no example downloads anything.
 *
 *   sticker  a one-channel mask: a bold slanted "95" inside the outline of a
 *            rounded badge (signed-distance shapes, 4 x 4 supersampled).
 *   dirt     a one-channel mask, tileable in s: fractal value noise gathered
 *            in the crevices of a cellular (Voronoi) pattern and weighted
 *            toward the bottom of the image (the ground).
 *   flakes   a tangent-space normal map, tileable: Voronoi metallic flakes,
 *            each with its own tilt, plus fine scratches along one main
 *            direction (V-grooves), for `mtl b2r`.
 *   scratches the same scratches alone on a flat surface (a clear coat's
 *            wear), a tangent-space normal map for `mtl b2r`.
 *
 * Normal maps encode n as (n + 1) / 2 in R, G, B, with x along +s (right),
 * y along +t (down the rows) and z out of the surface. OUT's extension picks
 * the format: .png 8-bit masks and 16-bit normals, .tx a float MIP texture,
 * anything else (.exr, .tif) float. Every run with the same KIND, --size and
 * --seed writes the same texels.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "mtl/texture.h"

#define TEXGEN_DEFAULT_SIZE 512
#define TEXGEN_MAX_SIZE 8192
/* Supersampling of the sticker's shapes, per axis. */
#define STICKER_SUPERSAMPLE 4
/* Flakes: mean flake diameter in texels at any size (cells = size / this). */
#define FLAKE_CELL_TEXELS 8
/* Flakes: RMS tilt of a flake normal, radians. */
#define FLAKE_TILT 0.18f
/* Scratches: per 10^4 texels, the slope of a groove's walls, half width in texels. */
#define SCRATCHES_PER_1E4 4.0f
#define SCRATCH_SLOPE 0.35f
#define SCRATCH_HALF_WIDTH 0.9f
/* Scratches: main direction (along s) and the spread of their angles, radians. */
#define SCRATCH_SPREAD 0.12f

typedef struct texgen_job {
    unsigned size;
    uint64_t seed;
} texgen_job;

static float smoothstepf(float a, float b, float x)
{
    float t = (x - a) / (b - a);
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    return t * t * (3 - 2 * t);
}

/* A hash of integer lattice point (x, y) and a seed to [0, 1). */
static float lattice(int x, int y, uint64_t seed)
{
    uint64_t h = (uint64_t)(uint32_t)x * 0x9e3779b97f4a7c15ull ^
                 (uint64_t)(uint32_t)y * 0xc2b2ae3d27d4eb4full ^ seed * 0x165667b19e3779f9ull;
    h ^= h >> 31;
    h *= 0xbf58476d1ce4e5b9ull;
    h ^= h >> 29;
    return (float)(h >> 40) * 0x1p-24f;
}

static int wrap(int i, int n) { return ((i % n) + n) % n; }

/* ------------------------------------------------------------ sticker -- */

/* Distance from p to the segment a-b. */
static float segment_distance(float px, float py, float ax, float ay, float bx, float by)
{
    float dx = bx - ax, dy = by - ay;
    float t = ((px - ax) * dx + (py - ay) * dy) / (dx * dx + dy * dy);
    t = t < 0 ? 0 : (t > 1 ? 1 : t);
    float ex = px - ax - t * dx, ey = py - ay - t * dy;
    return sqrtf(ex * ex + ey * ey);
}

/* Signed distance to a rounded rectangle of half sizes (hx, hy), radius r. */
static float rounded_box(float x, float y, float hx, float hy, float r)
{
    float qx = fabsf(x) - hx + r, qy = fabsf(y) - hy + r;
    float ox = qx > 0 ? qx : 0, oy = qy > 0 ? qy : 0;
    float inside = qx > qy ? qx : qy;
    return sqrtf(ox * ox + oy * oy) + (inside < 0 ? inside : 0) - r;
}

/* Seven-segment digit shapes: bit a (top), b (top right), c (bottom right),
 * d (bottom), e (bottom left), f (top left), g (middle). */
static const unsigned digit_segments[10] = {0x3f, 0x06, 0x5b, 0x4f, 0x66,
                                            0x6d, 0x7d, 0x07, 0x7f, 0x6f};

/* Distance to a bold digit of height 2h, width h, centred at the origin. */
static float digit_distance(int digit, float x, float y, float h)
{
    static const float seg[7][4] = {
        {-0.5f, -1, 0.5f, -1}, {0.5f, -1, 0.5f, 0}, {0.5f, 0, 0.5f, 1}, {-0.5f, 1, 0.5f, 1},
        {-0.5f, 0, -0.5f, 1},  {-0.5f, -1, -0.5f, 0}, {-0.5f, 0, 0.5f, 0}};
    float best = 1e9f;
    for (int s = 0; s < 7; s++) {
        if (!(digit_segments[digit] >> s & 1))
            continue;
        float d = segment_distance(x, y, seg[s][0] * h, seg[s][1] * h, seg[s][2] * h,
                                   seg[s][3] * h);
        best = d < best ? d : best;
    }
    return best;
}

/* The sticker's coverage at (x, y) in [-1, 1]^2: badge outline or "95". */
static int sticker_inside(float x, float y)
{
    float box = rounded_box(x, y, 0.9f, 0.62f, 0.22f);
    if (fabsf(box + 0.04f) < 0.035f)
        return 1; /* the outline ring */
    float h = 0.36f, slant = 0.18f, stroke = 0.085f;
    float xs = x + slant * y; /* italic shear */
    return digit_distance(9, xs + 0.3f, y, h) < stroke ||
           digit_distance(5, xs - 0.3f, y, h) < stroke;
}

static void make_sticker(const texgen_job *job, float *px)
{
    unsigned n = job->size;
    const int ss = STICKER_SUPERSAMPLE;
    for (unsigned j = 0; j < n; j++) {
        for (unsigned i = 0; i < n; i++) {
            int hits = 0;
            for (int b = 0; b < ss; b++)
                for (int a = 0; a < ss; a++) {
                    float x = 2 * (i + (a + 0.5f) / ss) / n - 1;
                    float y = 2 * (j + (b + 0.5f) / ss) / n - 1;
                    hits += sticker_inside(x, y);
                }
            px[j * n + i] = (float)hits / (ss * ss);
        }
    }
}

/* --------------------------------------------------------------- dirt -- */

/* Periodic value noise with `period` cells across [0, 1), smooth-stepped. */
static float value_noise(float u, float v, int period, uint64_t seed)
{
    float x = u * period, y = v * period;
    int x0 = (int)floorf(x), y0 = (int)floorf(y);
    float fx = smoothstepf(0, 1, x - x0), fy = smoothstepf(0, 1, y - y0);
    float a = lattice(wrap(x0, period), wrap(y0, period), seed);
    float b = lattice(wrap(x0 + 1, period), wrap(y0, period), seed);
    float c = lattice(wrap(x0, period), wrap(y0 + 1, period), seed);
    float d = lattice(wrap(x0 + 1, period), wrap(y0 + 1, period), seed);
    return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy;
}

/* Six octaves of value noise, in [0, 1]. */
static float fractal_noise(float u, float v, uint64_t seed)
{
    float sum = 0, amp = 0.5f, norm = 0;
    for (int o = 0; o < 6; o++) {
        sum += amp * value_noise(u, v, 4 << o, seed + (uint64_t)o);
        norm += amp;
        amp *= 0.5f;
    }
    return sum / norm;
}

/* Periodic Voronoi of `cells` jittered points a side: F2 - F1 (0 on the
 * borders between cells) and the index of the nearest cell. */
static float voronoi(float u, float v, int cells, uint64_t seed, int *nearest)
{
    float x = u * cells, y = v * cells;
    int cx = (int)floorf(x), cy = (int)floorf(y);
    float f1 = 1e9f, f2 = 1e9f;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int gx = cx + dx, gy = cy + dy;
            int wx = wrap(gx, cells), wy = wrap(gy, cells);
            float qx = gx + lattice(wx, wy, seed), qy = gy + lattice(wx, wy, seed ^ 0x5bd1e995u);
            float d = sqrtf((qx - x) * (qx - x) + (qy - y) * (qy - y));
            if (d < f1) {
                f2 = f1, f1 = d;
                if (nearest)
                    *nearest = wy * cells + wx;
            } else if (d < f2) {
                f2 = d;
            }
        }
    return f2 - f1;
}

static void make_dirt(const texgen_job *job, float *px)
{
    unsigned n = job->size;
    for (unsigned j = 0; j < n; j++) {
        float v = (j + 0.5f) / n;
        float ground = smoothstepf(0.35f, 1.0f, v);
        for (unsigned i = 0; i < n; i++) {
            float u = (i + 0.5f) / n;
            float noise = fractal_noise(u, v, job->seed);
            float crevice = 1 - smoothstepf(0.0f, 0.12f, voronoi(u, v, 6, job->seed + 17, NULL));
            float m = smoothstepf(0.42f, 0.72f, 0.6f * noise + 0.45f * ground) +
                      0.9f * crevice * noise * (0.35f + 0.65f * ground);
            px[j * n + i] = m < 0 ? 0 : (m > 1 ? 1 : m);
        }
    }
}

/* ------------------------------------------------------------- flakes -- */

/* Add the slopes of one scratch (a V-groove along a segment) to sx, sy. */
static void add_scratch(unsigned n, float *sx, float *sy, cli_rng *rng)
{
    float cx = cli_rng_float(rng) * n, cy = cli_rng_float(rng) * n;
    float len = (0.05f + 0.25f * cli_rng_float(rng)) * n;
    float g = (cli_rng_float(rng) + cli_rng_float(rng) + cli_rng_float(rng) - 1.5f);
    float angle = g * 2 * SCRATCH_SPREAD; /* about the main direction, +s */
    float dx = cosf(angle), dy = sinf(angle);
    float depth = SCRATCH_SLOPE * (0.5f + cli_rng_float(rng));
    int x0 = (int)floorf(cx - 0.5f * len * fabsf(dx) - 2), x1 = (int)ceilf(cx + 0.5f * len * fabsf(dx) + 2);
    int y0 = (int)floorf(cy - 0.5f * len * fabsf(dy) - 2), y1 = (int)ceilf(cy + 0.5f * len * fabsf(dy) + 2);
    for (int y = y0; y <= y1; y++)
        for (int x = x0; x <= x1; x++) {
            float rx = x + 0.5f - cx, ry = y + 0.5f - cy;
            float along = rx * dx + ry * dy, across = -rx * dy + ry * dx;
            if (fabsf(along) > 0.5f * len || fabsf(across) > SCRATCH_HALF_WIDTH)
                continue;
            /* Walls slope down toward the groove's centre line; the groove
             * fades out at its two ends. */
            float fade = 1 - smoothstepf(0.35f * len, 0.5f * len, fabsf(along));
            float s = (across > 0 ? 1.0f : -1.0f) * depth * fade;
            size_t k = (size_t)wrap(y, (int)n) * n + (size_t)wrap(x, (int)n);
            sx[k] += s * -dy; /* the slope points across the groove */
            sy[k] += s * dx;
        }
}

/* The flakes' normal map, or with `flakes` 0 the scratches alone. */
static void make_normals(const texgen_job *job, float *px, int flakes)
{
    unsigned n = job->size;
    int cells = (int)(n / FLAKE_CELL_TEXELS) > 1 ? (int)(n / FLAKE_CELL_TEXELS) : 1;
    size_t count = (size_t)n * n;
    float *sx = calloc(count, sizeof *sx), *sy = calloc(count, sizeof *sy);
    if (!sx || !sy) {
        free(sx), free(sy);
        return;
    }
    for (unsigned j = 0; flakes && j < n; j++)
        for (unsigned i = 0; i < n; i++) {
            int cell = 0;
            voronoi((i + 0.5f) / n, (j + 0.5f) / n, cells, job->seed, &cell);
            /* Tilt: Rayleigh with RMS FLAKE_TILT; azimuth uniform. */
            float u1 = lattice(cell, 1, job->seed + 3), u2 = lattice(cell, 2, job->seed + 3);
            float tilt = FLAKE_TILT * sqrtf(-logf(1 - u1));
            float t = tanf(tilt);
            sx[(size_t)j * n + i] = t * cosf(6.2831853f * u2);
            sy[(size_t)j * n + i] = t * sinf(6.2831853f * u2);
        }
    cli_rng rng;
    cli_rng_seed(&rng, job->seed, 0x7363);
    unsigned scratches = (unsigned)(SCRATCHES_PER_1E4 * (float)count / 1e4f);
    for (unsigned k = 0; k < scratches; k++)
        add_scratch(n, sx, sy, &rng);
    for (size_t k = 0; k < count; k++) {
        /* The normal of slopes (sx, sy): n = (-sx, -sy, 1) / |.|. */
        float inv = 1 / sqrtf(sx[k] * sx[k] + sy[k] * sy[k] + 1);
        px[3 * k + 0] = 0.5f * (-sx[k] * inv + 1);
        px[3 * k + 1] = 0.5f * (-sy[k] * inv + 1);
        px[3 * k + 2] = 0.5f * (inv + 1);
    }
    free(sx);
    free(sy);
}

/* ----------------------------------------------------------- command -- */

/* Whether s ends with the lower-case `suffix`, in any case. */
static int ends_with(const char *s, const char *suffix)
{
    size_t a = strlen(s), b = strlen(suffix);
    if (a < b)
        return 0;
    for (size_t i = 0; i < b; i++) {
        char c = s[a - b + i];
        if ((c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c) != suffix[i])
            return 0;
    }
    return 1;
}

/* Parse --size: N, or NxN. */
static int parse_texgen_size(const cli_command *cmd, const char *text, unsigned *out)
{
    const char *x = strchr(text, 'x');
    char first[32];
    size_t len = x ? (size_t)(x - text) : strlen(text);
    if (len == 0 || len >= sizeof first)
        return cli_usage_error(cmd, "--size needs N or NxN, not '%s'", text);
    memcpy(first, text, len);
    first[len] = 0;
    if (x && strcmp(first, x + 1) != 0)
        return cli_usage_error(cmd, "--size of a texture is square: N or NxN, not '%s'", text);
    uint64_t n = 0;
    int rc = cli_parse_count(cmd, "size", first, 8, TEXGEN_MAX_SIZE, &n);
    *out = (unsigned)n;
    return rc;
}

/* `mtl texgen`: see the file comment. */
int cli_run_texgen(const cli_command *cmd, const cli_args *args)
{
    const char *kind = args->files[0];
    int normals = strcmp(kind, "flakes") == 0 || strcmp(kind, "scratches") == 0;
    int channels = normals ? 3 : 1;
    if (strcmp(kind, "sticker") != 0 && strcmp(kind, "dirt") != 0 && channels == 1)
        return cli_usage_error(cmd, "unknown texture kind '%s' (sticker, dirt, flakes or "
                               "scratches)", kind);
    if (!args->output)
        return cli_usage_error(cmd, "texgen needs -o OUT");
    texgen_job job = {TEXGEN_DEFAULT_SIZE, 1};
    if (args->value[CLI_OPT_SIZE] &&
        parse_texgen_size(cmd, args->value[CLI_OPT_SIZE], &job.size) != CLI_EXIT_OK)
        return CLI_EXIT_USAGE;
    if (args->value[CLI_OPT_SEED] &&
        cli_parse_count(cmd, "seed", args->value[CLI_OPT_SEED], 0, 9007199254740992.0,
                        &job.seed) != CLI_EXIT_OK)
        return CLI_EXIT_USAGE;
    mtl_texture_image img = {job.size, job.size, (unsigned)channels, NULL};
    img.pixels = calloc((size_t)job.size * job.size * (size_t)channels, sizeof(float));
    if (!img.pixels)
        return cli_input_error("out of memory for a %u x %u texture", job.size, job.size);
    if (normals)
        make_normals(&job, img.pixels, strcmp(kind, "flakes") == 0);
    else if (strcmp(kind, "sticker") == 0)
        make_sticker(&job, img.pixels);
    else
        make_dirt(&job, img.pixels);
    mtl_error err = {{0}};
    int png = ends_with(args->output, ".png");
    mtl_texture_bits bits = !png ? MTL_TEXTURE_BITS_FLOAT
                                 : (channels == 3 ? MTL_TEXTURE_BITS_16 : MTL_TEXTURE_BITS_8);
    int rc = ends_with(args->output, ".tx")
                 ? mtl_texture_image_write_mip(args->output, &img, NULL, &err)
                 : mtl_texture_image_write(args->output, &img, bits, NULL, &err);
    free(img.pixels);
    if (rc != 0)
        return cli_input_error("%s", err.message);
    printf("wrote %s: %s, %u x %u, %d channel%s, seed %llu\n", args->output, kind, job.size,
           job.size, channels, channels == 1 ? "" : "s", (unsigned long long)job.seed);
    return CLI_EXIT_OK;
}
