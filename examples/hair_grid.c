/*
 * examples/hair_grid.c - the hair albedo test grid of the course notes'
 * Figure 14, with the public API only (mtl/compiler.h, mtl/preview.h).
 *
 * Columns: four fibre colours (blond, brown, red, black). Rows:
 *   a  the input albedo, as flat swatches;
 *   b  no inversion (the colour is the single-fibre colour, hairColorSource
 *      fibre), white furnace, direct light only and no shadowing;
 *   c  no inversion, white furnace, global illumination and shadowing;
 *   d  with inversion (hairColorSource volume: the colour is the groom's
 *      perceived colour), white furnace, global illumination and shadowing;
 *   e  with inversion, interior lighting (the built-in studio);
 *   f  with inversion, exterior lighting (the built-in sky and sun).
 * Each cell is one `mtl preview` hair scene (a ball of fibres), rendered in
 * the same process and pasted into one image, labelled, and written through
 * the project's OCIO sRGB view. It prints each cell's centre disc mean, and
 * for rows d to f that mean over a white groom's (no absorption) under the
 * same light: the centre's colour relative to white hair there (the
 * perceived colour of docs/hair.md, taken over the centre disc instead of
 * every fibre path, which the public API does not single out).
 *
 * Usage: hair_grid OUT.png [CELL_PIXELS [SPP [THREADS]]]   (defaults 128, 32, 0)
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/color.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"

#define COLOURS 4
#define ROWS 6
/* Path depth of the global-illumination rows: a dense groom needs many
 * bounces for light colours (Russian roulette ends most paths far earlier). */
#define GI_DEPTH 64

typedef struct fibre_colour {
    const char *name;
    float rgb[3]; /* scene-linear lin_rec709 */
} fibre_colour;

static const fibre_colour colours[COLOURS] = {
    {"blond", {0.80f, 0.60f, 0.34f}},
    {"brown", {0.30f, 0.17f, 0.09f}},
    {"red", {0.55f, 0.17f, 0.07f}},
    {"black", {0.05f, 0.04f, 0.035f}},
};

static const char *const row_names[ROWS] = {
    "a input albedo", "b no inversion, direct, unshadowed", "c no inversion, GI + shadows",
    "d inversion, furnace", "e inversion, interior", "f inversion, exterior"};

/* Compile the hair material of colour c with the colour source `source`;
 * c NULL: a white fibre (no absorption). */
static int make_block(const fibre_colour *c, const char *source, mtl_block *out)
{
    char text[512];
    if (c)
        snprintf(text, sizeof text,
                 "material Hair { hair { hairColorSource = %s; hairColor = rgb(%g, %g, %g); } }",
                 source, c->rgb[0], c->rgb[1], c->rgb[2]);
    else
        snprintf(text, sizeof text,
                 "material White { hair { hairColorSource = absorption; hairAbsorption = 0; } }");
    mtl_compiler *cc = mtl_compiler_create(NULL);
    int rc = cc ? mtl_compiler_compile_text(cc, "hair_grid.mtl", text, strlen(text), NULL, out) : -1;
    if (rc != 0 && cc) mtl_diags_print(mtl_compiler_diags(cc), mtl_compiler_sources(cc), stderr);
    mtl_compiler_destroy(&cc);
    return rc;
}

/* Copy a cell's beauty image into the sheet at column col, row row. */
static void paste(float *sheet, uint32_t sheet_w, uint32_t cell, uint32_t col, uint32_t row,
                  const float *pixels)
{
    for (uint32_t y = 0; y < cell; y++)
        memcpy(sheet + 3 * ((size_t)(row * cell + y) * sheet_w + col * cell),
               pixels + 3 * (size_t)y * cell, 3 * cell * sizeof(float));
}

static void swatch(float *sheet, uint32_t sheet_w, uint32_t cell, uint32_t col,
                   const float rgb[3])
{
    for (uint32_t y = cell / 8; y < cell - cell / 8; y++)
        for (uint32_t x = cell / 8; x < cell - cell / 8; x++)
            memcpy(sheet + 3 * ((size_t)y * sheet_w + col * cell + x), rgb, 3 * sizeof(float));
}

/* Mean scene-linear colour of the cell's central disc (a fifth of the cell
 * across, well inside the ball, where nearly every camera ray meets fibres):
 * the ball's perceived colour, printed for docs/hair_preview.md. */
static void centre_mean(const float *pixels, uint32_t cell, double out[3])
{
    double sum[3] = {0, 0, 0}, r = 0.1 * cell, c = 0.5 * cell;
    uint32_t n = 0;
    for (uint32_t y = 0; y < cell; y++)
        for (uint32_t x = 0; x < cell; x++) {
            double dx = x + 0.5 - c, dy = y + 0.5 - c;
            if (dx * dx + dy * dy > r * r) continue;
            for (int k = 0; k < 3; k++) sum[k] += pixels[3 * ((size_t)y * cell + x) + k];
            n++;
        }
    for (int k = 0; k < 3; k++) out[k] = n ? sum[k] / n : 0;
}

/* Render one hair scene of row `row`'s light and depth: colour c (NULL: the
 * white groom) with colour source `source`. *img is the caller's to free. */
static int render_one(const fibre_colour *c, const char *source, uint32_t cell, uint32_t spp,
                      uint32_t threads, uint32_t row, mtl_preview_image *img)
{
    mtl_block b;
    if (make_block(c, source, &b) != 0) return -1;
    mtl_preview_options o;
    memset(&o, 0, sizeof o);
    o.width = o.height = cell;
    o.spp = spp;
    o.threads = threads;
    o.seed = 1;
    o.scene = MTL_PREVIEW_SCENE_HAIR;
    o.env = row == 4 ? MTL_PREVIEW_ENV_STUDIO : row == 5 ? MTL_PREVIEW_ENV_SKY
                                                         : MTL_PREVIEW_ENV_FURNACE;
    o.hair_unshadowed = row == 1;
    o.max_depth = row == 1 ? 1 : GI_DEPTH;
    const mtl_block *blocks[1] = {&b};
    mtl_error err = {{0}};
    if (mtl_preview_render(blocks, 1, &o, img, &err) != 0) {
        fprintf(stderr, "hair_grid: %s\n", err.message);
        return -1;
    }
    return 0;
}

/* Centre disc means of a white groom (no absorption) under the light of rows
 * d, e and f: what a perceived colour of 1 looks like there. */
static int white_centres(uint32_t cell, uint32_t spp, uint32_t threads, double white[ROWS][3])
{
    for (uint32_t row = 3; row < ROWS; row++) {
        mtl_preview_image img;
        if (render_one(NULL, "absorption", cell, spp, threads, row, &img) != 0) return -1;
        centre_mean(img.beauty, cell, white[row]);
        mtl_preview_image_free(&img);
    }
    return 0;
}

/* Render cell (col, row) of the grid (rows b to f) into the sheet. */
static int render_cell(float *sheet, uint32_t sheet_w, uint32_t cell, uint32_t spp,
                       uint32_t threads, uint32_t col, uint32_t row, double white[ROWS][3])
{
    mtl_preview_image img;
    if (render_one(&colours[col], row <= 2 ? "fibre" : "volume", cell, spp, threads, row,
                   &img) != 0)
        return -1;
    paste(sheet, sheet_w, cell, col, row, img.beauty);
    double m[3], w[3] = {1, 1, 1};
    centre_mean(img.beauty, cell, m);
    if (row >= 3) memcpy(w, white[row], sizeof w);
    const float *in = colours[col].rgb;
    printf("| %s | %c | %.3f %.3f %.3f | %.3f %.3f %.3f | %.3f %.3f %.3f | %.2f %.2f %.2f | "
           "%.1f |\n", colours[col].name, 'a' + (int)row, in[0], in[1], in[2], m[0], m[1], m[2],
           m[0] / w[0], m[1] / w[1], m[2] / w[2], m[0] / w[0] / in[0], m[1] / w[1] / in[1],
           m[2] / w[2] / in[2], img.seconds);
    fflush(stdout);
    mtl_preview_image_free(&img);
    return 0;
}

/* The labels: row names down the left of each row, colour names on row a. */
static mtl_preview_label *make_labels(uint32_t cell, uint32_t *count)
{
    mtl_preview_label *l = calloc(ROWS + COLOURS, sizeof *l);
    if (!l) return NULL;
    int size = (int)(cell / 11) < 9 ? 9 : (int)(cell / 11);
    for (uint32_t r = 0; r < ROWS; r++) {
        snprintf(l[r].text, sizeof l[r].text, "%s", row_names[r]);
        l[r].x = 3, l[r].y = (int)(r * cell) + 2, l[r].size = size;
    }
    for (uint32_t c = 0; c < COLOURS; c++) {
        mtl_preview_label *lb = &l[ROWS + c];
        snprintf(lb->text, sizeof lb->text, "%s", colours[c].name);
        lb->x = (int)(c * cell) + 3, lb->y = (int)cell - size - 3, lb->size = size;
    }
    *count = ROWS + COLOURS;
    return l;
}

static int write_sheet(const char *path, float *sheet, uint32_t cell, uint32_t spp)
{
    mtl_preview_image img;
    memset(&img, 0, sizeof img);
    img.width = COLOURS * cell, img.height = ROWS * cell, img.spp = spp;
    img.beauty = sheet;
    img.labels = make_labels(cell, &img.label_count);
    mtl_color_config *cfg = NULL;
    mtl_error err = {{0}};
    int rc = mtl_color_config_create(NULL, &cfg, &err);
    if (rc == 0)
        rc = mtl_preview_write_display(&img, NULL, cfg, "sRGB", "Standard", path, &err);
    if (rc != 0) fprintf(stderr, "hair_grid: %s\n", err.message);
    mtl_color_config_destroy(&cfg);
    free(img.labels);
    return rc;
}

static uint32_t arg(int argc, char **argv, int i, uint32_t def, uint32_t lo, uint32_t hi)
{
    if (argc <= i) return def;
    char *end = NULL;
    unsigned long v = strtoul(argv[i], &end, 10);
    if (!end || *end || v < lo || v > hi) {
        fprintf(stderr, "hair_grid: argument %d must be a whole number in [%u, %u]\n", i, lo, hi);
        exit(2);
    }
    return (uint32_t)v;
}

int main(int argc, char **argv)
{
    if (argc < 2 || argc > 5) {
        fprintf(stderr, "usage: hair_grid OUT.png [CELL_PIXELS [SPP [THREADS]]]\n");
        return 2;
    }
    uint32_t cell = arg(argc, argv, 2, 128, 16, 1024), spp = arg(argc, argv, 3, 32, 1, 65536);
    uint32_t threads = arg(argc, argv, 4, 0, 0, 256);
    float *sheet = calloc((size_t)COLOURS * cell * ROWS * cell * 3, sizeof(float));
    if (!sheet) return 1;
    int rc = 0;
    double white[ROWS][3];
    rc = white_centres(cell, spp, threads, white);
    printf("%ux%u cells, %u spp; centre disc mean (scene-linear) against the input colour; rows "
           "d-f also relative to a white groom's centre under the same light\n", cell, cell, spp);
    for (uint32_t row = 3; rc == 0 && row < ROWS; row++)
        printf("white groom, row %c: %.3f %.3f %.3f\n", 'a' + (int)row, white[row][0],
               white[row][1], white[row][2]);
    printf("| colour | row | input | centre mean | relative to white | ratio to input | seconds "
           "|\n|---|---|---|---|---|---|---|\n");
    for (uint32_t c = 0; c < COLOURS; c++) {
        swatch(sheet, COLOURS * cell, cell, c, colours[c].rgb);
        for (uint32_t r = 1; r < ROWS && rc == 0; r++)
            rc = render_cell(sheet, COLOURS * cell, cell, spp, threads, c, r, white);
    }
    if (rc == 0) rc = write_sheet(argv[1], sheet, cell, spp);
    if (rc == 0) fprintf(stderr, "hair_grid: wrote %s\n", argv[1]);
    free(sheet);
    return rc == 0 ? 0 : 1;
}
