/*
 * compiler/src/cli_preview.c - `mtl preview`: load (compile or read) the
 * blocks, path-trace a material ball or a contact sheet of them with
 * mtl/preview.h, and write a display image through an OCIO view and/or a
 * scene-linear EXR with the lobe and layer-mask AOVs.
 *
 * Nothing is written unless the whole render finished: every bad option,
 * file, view or output folder is refused before rendering; Ctrl-C stops the
 * render (exit 130) with nothing written; the image writers are atomic, and
 * when a later output fails the earlier ones of the same run are removed.
 */
#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "mtl/color.h"
#include "mtl/compiler.h"
#include "mtl/preview.h"
#include "mtl/texture.h"

/* Exit status after Ctrl-C: 128 + SIGINT, as shells report it. */
#define CLI_EXIT_INTERRUPTED 130
/* Default seed of `mtl preview`: the --seed help text's default. */
#define PREVIEW_DEFAULT_SEED 1
/* Width of the progress bar, in characters. */
#define PROGRESS_WIDTH 40

/* The layer masks to render: one per layer of the ball's surface, bottom to
 * top, named after the layer's material (NAME, NAME.2, ... when one repeats). */
typedef struct mask_list {
    mtl_preview_mask *items;                 /* the masks kept, in layer order */
    char (*names)[MTL_PREVIEW_AOV_NAME_MAX]; /* one per layer; items[].name points here */
    uint32_t count;                          /* entries in items */
} mask_list;

/* What the command line asks for. */
typedef struct preview_request {
    mtl_preview_options opt;
    const char *png;       /* -o: display-referred image, or NULL */
    const char *exr;       /* --exr: scene-linear EXR, or NULL */
    char display[64];      /* from --view DISPLAY/VIEW */
    char view[64];
    int aov_all;           /* --aov all: every lobe any block has active, every layer mask */
    int aov_masks;         /* --aov mask: every layer mask */
    int aov_named_masks;   /* --aov lists a mask.NAME */
    const char *aov_text;  /* the --aov list, whose mask.NAME words are matched after loading */
    mask_list masks;       /* what opt.masks points into */
} preview_request;

/* The blocks to render and their labels. */
typedef struct block_list {
    mtl_block *blocks;
    uint32_t count, cap;
} block_list;

/* ------------------------------------------------------------ options -- */

/* "WxH" with both in [1, MTL_PREVIEW_MAX_SIZE]. */
static int parse_size(const cli_command *cmd, const char *text, uint32_t *w, uint32_t *h)
{
    char *end = NULL;
    unsigned long a = strtoul(text, &end, 10), b = 0;
    int ok = end != text && (*end == 'x' || *end == 'X');
    if (ok) {
        const char *second = end + 1;
        b = strtoul(second, &end, 10);
        ok = end != second && *end == 0 && text[0] != '-' && second[0] != '-';
    }
    if (!ok || a < 1 || b < 1 || a > MTL_PREVIEW_MAX_SIZE || b > MTL_PREVIEW_MAX_SIZE)
        return cli_usage_error(cmd, "--size expects WxH with W and H in [1, %d], got '%s'",
                               MTL_PREVIEW_MAX_SIZE, text);
    *w = (uint32_t)a, *h = (uint32_t)b;
    return CLI_EXIT_OK;
}

static int parse_env(const char *text, mtl_preview_options *o)
{
    if (strcmp(text, "studio") == 0)
        o->env = MTL_PREVIEW_ENV_STUDIO;
    else if (strcmp(text, "furnace") == 0)
        o->env = MTL_PREVIEW_ENV_FURNACE;
    else if (strcmp(text, "sky") == 0)
        o->env = MTL_PREVIEW_ENV_SKY;
    else
        o->env = MTL_PREVIEW_ENV_FILE, o->env_path = text;
    return CLI_EXIT_OK;
}

static int parse_scene(const cli_command *cmd, const char *text, mtl_preview_options *o)
{
    if (strcmp(text, "ball") == 0)
        o->scene = MTL_PREVIEW_SCENE_BALL;
    else if (strcmp(text, "grid") == 0)
        o->scene = MTL_PREVIEW_SCENE_GRID;
    else if (strcmp(text, "hair") == 0)
        o->scene = MTL_PREVIEW_SCENE_HAIR;
    else
        return cli_usage_error(cmd, "--scene expects 'ball', 'grid' or 'hair', got '%s'", text);
    return CLI_EXIT_OK;
}

static int parse_subsurface(const cli_command *cmd, const char *text, mtl_preview_options *o)
{
    if (strcmp(text, "auto") == 0)
        o->subsurface = MTL_PREVIEW_SUBSURFACE_AUTO;
    else if (strcmp(text, "bssrdf") == 0)
        o->subsurface = MTL_PREVIEW_SUBSURFACE_BSSRDF;
    else if (strcmp(text, "lambert") == 0)
        o->subsurface = MTL_PREVIEW_SUBSURFACE_LAMBERT;
    else
        return cli_usage_error(cmd, "--subsurface expects 'auto', 'bssrdf' or 'lambert', got '%s'",
                               text);
    return CLI_EXIT_OK;
}

static int parse_shadows(const cli_command *cmd, const char *text, mtl_preview_options *o)
{
    if (strcmp(text, "on") == 0 || strcmp(text, "off") == 0) {
        o->hair_unshadowed = strcmp(text, "off") == 0;
        return CLI_EXIT_OK;
    }
    return cli_usage_error(cmd, "--shadows expects 'on' or 'off', got '%s'", text);
}

/* "DISPLAY/VIEW"; whether the config has them is checked once it is loaded. */
static int parse_view(const cli_command *cmd, const char *text, preview_request *r)
{
    const char *slash = strchr(text, '/');
    size_t dl = slash ? (size_t)(slash - text) : 0;
    if (!slash || dl == 0 || !slash[1] || dl >= sizeof r->display ||
        strlen(slash + 1) >= sizeof r->view)
        return cli_usage_error(cmd, "--view expects DISPLAY/VIEW (e.g. sRGB/Standard), got '%s'",
                               text);
    memcpy(r->display, text, dl);
    r->display[dl] = 0;
    snprintf(r->view, sizeof r->view, "%s", slash + 1);
    return CLI_EXIT_OK;
}

static int unknown_lobe(const cli_command *cmd, const char *word)
{
    for (int l = 0; l < MTL_LOBE_REAL_COUNT; l++)
        if (cli_is_close(word, mtl_lobe_name((mtl_lobe)l)))
            return cli_usage_error(cmd, "--aov: unknown lobe '%s'; did you mean '%s'?", word,
                                   mtl_lobe_name((mtl_lobe)l));
    if (cli_is_close(word, "mask"))
        return cli_usage_error(cmd, "--aov: unknown lobe '%s'; did you mean 'mask'?", word);
    return cli_usage_error(cmd, "--aov: unknown lobe '%s' (lobes: diffuse, backDiffuse, "
                                "specular, roughSpecular, clearcoat, iridescence, fuzz, "
                                "subsurface, singleScatter, glass; or mask, mask.NAME, all)",
                           word);
}

/* Whether p[0..n) is the word `w`. */
static int is_word(const char *p, size_t n, const char *w)
{
    return strlen(w) == n && strncmp(p, w, n) == 0;
}

/* Whether p[0..n) is "mask.NAME" with a NAME. */
static int is_mask_word(const char *p, size_t n)
{
    size_t k = strlen(MTL_PREVIEW_MASK_PREFIX);
    return n > k && strncmp(p, MTL_PREVIEW_MASK_PREFIX, k) == 0;
}

/* One word p[0..n) of the --aov list: a lobe name, "all", "mask" or
 * "mask.NAME" (matched against the layers once the file is compiled). */
static int parse_aov_word(const cli_command *cmd, const char *p, size_t n, preview_request *r)
{
    char word[32];
    snprintf(word, sizeof word, "%.*s", (int)(n < sizeof word ? n : sizeof word - 1), p);
    int lobe = mtl_lobe_find(word, (uint32_t)strlen(word));
    if (is_word(p, n, "all"))
        r->aov_all = 1;
    else if (is_word(p, n, "mask"))
        r->aov_masks = 1;
    else if (is_mask_word(p, n))
        r->aov_named_masks = 1;
    else if (lobe < 0 || lobe >= MTL_LOBE_REAL_COUNT || n >= sizeof word)
        return unknown_lobe(cmd, word);
    else
        r->opt.aov_lobes |= 1u << lobe;
    return CLI_EXIT_OK;
}

/* "AOV,AOV,..." of lobe names, mask, mask.NAME and all. */
static int parse_aovs(const cli_command *cmd, const char *text, preview_request *r)
{
    int rc = CLI_EXIT_OK;
    for (const char *p = text; rc == CLI_EXIT_OK && *p;) {
        size_t n = strcspn(p, ",");
        rc = parse_aov_word(cmd, p, n, r);
        p += n + (p[n] == ',');
    }
    r->aov_text = text;
    if (rc == CLI_EXIT_OK && !r->aov_all && !r->aov_masks && !r->aov_named_masks &&
        !r->opt.aov_lobes)
        return cli_usage_error(cmd, "--aov expects AOV,... (lobe names, mask, mask.NAME or "
                                    "'all'), got '%s'", text);
    return rc;
}

static int parse_counts(const cli_command *cmd, const char *const *v, mtl_preview_options *o)
{
    uint64_t n = 0;
    int rc = CLI_EXIT_OK;
    if (v[CLI_OPT_SPP] &&
        (rc = cli_parse_count(cmd, "spp", v[CLI_OPT_SPP], 1, MTL_PREVIEW_MAX_SPP, &n)) == 0)
        o->spp = (uint32_t)n;
    if (rc == 0 && v[CLI_OPT_THREADS] &&
        (rc = cli_parse_count(cmd, "threads", v[CLI_OPT_THREADS], 1, MTL_PREVIEW_MAX_THREADS,
                              &n)) == 0)
        o->threads = (uint32_t)n;
    if (rc == 0 && v[CLI_OPT_MAX_DEPTH] &&
        (rc = cli_parse_count(cmd, "max-depth", v[CLI_OPT_MAX_DEPTH], 1, MTL_PREVIEW_MAX_DEPTH,
                              &n)) == 0)
        o->max_depth = (uint32_t)n;
    o->seed = PREVIEW_DEFAULT_SEED;
    if (rc == 0 && v[CLI_OPT_SEED])
        rc = cli_parse_count(cmd, "seed", v[CLI_OPT_SEED], 0, 9007199254740992.0, &o->seed);
    return rc;
}

static int has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static int parse_outputs(const cli_command *cmd, const cli_args *a, preview_request *r)
{
    r->png = a->output;
    r->exr = a->value[CLI_OPT_EXR];
    if (!r->png && !r->exr)
        return cli_usage_error(cmd, "'mtl preview' needs an output: -o OUT.png and/or "
                                    "--exr OUT.exr");
    if (r->png && (has_suffix(r->png, ".exr") || has_suffix(r->png, ".hdr")))
        return cli_usage_error(cmd, "-o writes a display image (e.g. OUT.png); use --exr for '%s'",
                               r->png);
    if (r->exr && !has_suffix(r->exr, ".exr"))
        return cli_usage_error(cmd, "--exr expects a file name ending in .exr, got '%s'", r->exr);
    return CLI_EXIT_OK;
}

static int parse_request(const cli_command *cmd, const cli_args *a, preview_request *r)
{
    memset(r, 0, sizeof *r);
    snprintf(r->display, sizeof r->display, "sRGB");
    snprintf(r->view, sizeof r->view, "Standard");
    const char *const *v = a->value;
    int rc = parse_outputs(cmd, a, r);
    if (rc == 0 && v[CLI_OPT_SIZE])
        rc = parse_size(cmd, v[CLI_OPT_SIZE], &r->opt.width, &r->opt.height);
    if (rc == 0) rc = parse_counts(cmd, v, &r->opt);
    if (rc == 0 && v[CLI_OPT_ENV]) rc = parse_env(v[CLI_OPT_ENV], &r->opt);
    if (rc == 0 && v[CLI_OPT_SCENE]) rc = parse_scene(cmd, v[CLI_OPT_SCENE], &r->opt);
    if (rc == 0 && v[CLI_OPT_SUBSURFACE])
        rc = parse_subsurface(cmd, v[CLI_OPT_SUBSURFACE], &r->opt);
    if (rc == 0 && v[CLI_OPT_SHADOWS]) rc = parse_shadows(cmd, v[CLI_OPT_SHADOWS], &r->opt);
    if (rc == 0 && v[CLI_OPT_VIEW]) rc = parse_view(cmd, v[CLI_OPT_VIEW], r);
    if (rc == 0 && v[CLI_OPT_AOV]) rc = parse_aovs(cmd, v[CLI_OPT_AOV], r);
    if (rc == 0 && r->opt.scene == MTL_PREVIEW_SCENE_GRID && a->surface)
        rc = cli_usage_error(cmd, "--surface does not apply to --scene grid (it shows every "
                                  "surface)");
    if (rc == 0 && r->opt.scene == MTL_PREVIEW_SCENE_GRID && (r->aov_masks || r->aov_named_masks))
        rc = cli_usage_error(cmd, "--aov mask needs --scene ball: the balls of a contact sheet "
                                  "each have their own layers");
    return rc;
}

/* ------------------------------------------------------------- blocks -- */

static mtl_block *next_block(block_list *l)
{
    if (l->count == l->cap) {
        uint32_t cap = l->cap ? 2 * l->cap : 16;
        mtl_block *b = realloc(l->blocks, cap * sizeof *b);
        if (!b) return NULL;
        l->blocks = b, l->cap = cap;
    }
    return &l->blocks[l->count];
}

/* Append the block of `surface` (NULL: the file's default) of `path`. */
static int add_block(const cli_args *args, const char *path, const char *surface, block_list *l)
{
    if (l->count >= MTL_PREVIEW_MAX_BLOCKS)
        return cli_input_error("--scene grid: more than %d surfaces", MTL_PREVIEW_MAX_BLOCKS);
    mtl_block *b = next_block(l);
    if (!b) return cli_input_error("out of memory");
    cli_args one = *args;
    one.surface = surface;
    int rc = cli_load_block(&one, path, b);
    /* A contact sheet of balls has no place for a fibre: hair is left out. */
    if (rc == CLI_EXIT_OK && b->kind == MTL_BLOCK_HAIR)
        fprintf(stderr, "mtl: note: %s: hair surface '%s' left out of the grid (preview it on "
                "its own)\n", path, b->surface);
    else if (rc == CLI_EXIT_OK)
        l->count++;
    return rc;
}

/* The names of the surfaces `path` defines (checked, not compiled). */
static int list_surfaces(const cli_args *args, const char *path, mtl_compiler **out)
{
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.import_dirs = args->import_dirs;
    opt.import_dir_count = args->import_dir_count;
    opt.stdlib_dir = args->stdlib_dir;
    opt.warnings_as_errors = args->warnings_as_errors;
    *out = mtl_compiler_create(&opt);
    if (!*out) return cli_input_error("out of memory");
    if (mtl_compiler_check(*out, path) == 0) return CLI_EXIT_OK;
    mtl_diags_print(mtl_compiler_diags(*out), mtl_compiler_sources(*out), stderr);
    return CLI_EXIT_INPUT;
}

/* Every surface of one file (its single material when it has none). */
static int add_file_surfaces(const cli_args *args, const char *path, block_list *l)
{
    if (has_suffix(path, ".mtlb")) return add_block(args, path, NULL, l);
    mtl_compiler *c = NULL;
    int rc = list_surfaces(args, path, &c);
    uint32_t n = rc == CLI_EXIT_OK ? mtl_compiler_surface_count(c) : 0;
    if (rc == CLI_EXIT_OK && n == 0) rc = add_block(args, path, NULL, l);
    for (uint32_t i = 0; rc == CLI_EXIT_OK && i < n; i++)
        rc = add_block(args, path, mtl_compiler_surface_name(c, i), l);
    mtl_compiler_destroy(&c);
    return rc;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The *.mtl files of folder `dir`, in name order. */
static int add_folder(const cli_args *args, const char *dir, block_list *l)
{
    DIR *d = opendir(dir);
    if (!d) return cli_input_error("%s: cannot open the folder", dir);
    char **names = NULL;
    size_t count = 0, cap = 0;
    int rc = CLI_EXIT_OK;
    for (struct dirent *e; rc == CLI_EXIT_OK && (e = readdir(d)) != NULL;) {
        if (!has_suffix(e->d_name, ".mtl") || e->d_name[0] == '.') continue;
        if (count == cap) {
            char **grown = realloc(names, (cap = cap ? 2 * cap : 32) * sizeof *names);
            if (!grown) rc = cli_input_error("out of memory");
            else names = grown;
        }
        if (rc == CLI_EXIT_OK && !(names[count++] = strdup(e->d_name)))
            rc = cli_input_error("out of memory"), count--;
    }
    closedir(d);
    if (rc == CLI_EXIT_OK && count == 0)
        rc = cli_input_error("%s: no .mtl files in the folder", dir);
    if (count) qsort(names, count, sizeof *names, compare_names);
    for (size_t i = 0; i < count; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        if (rc == CLI_EXIT_OK) rc = add_file_surfaces(args, path, l);
        free(names[i]);
    }
    free(names);
    return rc;
}

static int is_folder(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

/* FILE "stdlib" (when no such file exists): the standard material folder,
 * looked up as the compiler does (--stdlib, $MTL_STDLIB_DIR, installed, source tree). */
static const char *stdlib_folder(const cli_args *args)
{
    const char *env = getenv("MTL_STDLIB_DIR");
    if (args->stdlib_dir) return args->stdlib_dir;
    if (env && env[0]) return env;
    if (is_folder(MTL_DATA_DIR "/stdlib")) return MTL_DATA_DIR "/stdlib";
    return MTL_SOURCE_DIR "/stdlib_materials";
}

/* ------------------------------------------------------- layer masks -- */

static void free_masks(mask_list *m)
{
    free(m->items);
    free(m->names);
    memset(m, 0, sizeof *m);
}

/* The AOV name of layer `index`: its material, then ".K" for the K-th layer
 * (K >= 2, from the bottom) of the same material. */
static int layer_mask_name(const mtl_compiler *c, uint32_t index, const mtl_layer_info *info,
                           char *out)
{
    uint32_t uses = 1;
    for (uint32_t j = 0; j < index; j++) {
        mtl_layer_info below;
        if (mtl_compiler_layer_info(c, j, &below) == 0 &&
            strcmp(below.material, info->material) == 0)
            uses++;
    }
    size_t room = MTL_PREVIEW_AOV_NAME_MAX - strlen(MTL_PREVIEW_MASK_PREFIX); /* with the NUL */
    int w = uses == 1 ? snprintf(out, room, "%s", info->material)
                      : snprintf(out, room, "%s.%u", info->material, uses);
    if (w < 0 || (size_t)w >= room)
        return cli_input_error("%s:%u:%u: layer '%s': too long a name for a mask AOV (at most "
                               "%zu bytes)", info->file, info->line, info->column,
                               info->material, room - 1);
    return CLI_EXIT_OK;
}

/* Every layer's mask of the surface `c` compiled, bottom to top. */
static int name_layer_masks(const mtl_compiler *c, mask_list *m)
{
    uint32_t n = mtl_compiler_layer_count(c);
    if (n > MTL_PREVIEW_MAX_MASKS)
        return cli_input_error("--aov mask: the surface has %u layers; at most %d masks can be "
                               "rendered", n, MTL_PREVIEW_MAX_MASKS);
    m->items = calloc(n ? n : 1, sizeof *m->items);
    m->names = calloc(n ? n : 1, sizeof *m->names);
    if (!m->items || !m->names) return cli_input_error("out of memory");
    for (uint32_t i = 0; i < n; i++) {
        mtl_layer_info info;
        mtl_compiler_layer_info(c, i, &info);
        int rc = layer_mask_name(c, i, &info, m->names[i]);
        if (rc != CLI_EXIT_OK) return rc;
        if (info.mask < 0)
            return cli_input_error("--aov mask: the mask of layer '%s' (%s:%u:%u) varies over "
                                   "the surface; mask AOVs are rendered for constant masks "
                                   "only", info.material, info.file, info.line, info.column);
        m->items[i].name = m->names[i];
        m->items[i].value = info.mask;
        m->count = i + 1;
    }
    return CLI_EXIT_OK;
}

/* Index of the mask called name[0..n), or -1. */
static int find_mask(const mask_list *m, const char *name, size_t n)
{
    for (uint32_t i = 0; i < m->count; i++)
        if (is_word(name, n, m->items[i].name)) return (int)i;
    return -1;
}

static int unknown_mask(const mask_list *m, const char *word, size_t n)
{
    char known[512] = "";
    size_t used = 0;
    for (uint32_t i = 0; i < m->count && used < sizeof known; i++) {
        int w = snprintf(known + used, sizeof known - used, "%s%s%s", i ? ", " : "",
                         MTL_PREVIEW_MASK_PREFIX, m->items[i].name);
        used += w > 0 ? (size_t)w : 0;
    }
    return cli_input_error("--aov: the surface has no layer mask '%.*s' (its masks: %s)", (int)n,
                           word, known);
}

/* Keep only the masks the --aov list names as mask.NAME, in layer order. */
static int keep_named_masks(const char *list, mask_list *m)
{
    unsigned char keep[MTL_PREVIEW_MAX_MASKS] = {0};
    size_t k = strlen(MTL_PREVIEW_MASK_PREFIX);
    for (const char *p = list; *p;) {
        size_t n = strcspn(p, ",");
        int i = is_mask_word(p, n) ? find_mask(m, p + k, n - k) : -2;
        if (i == -1) return unknown_mask(m, p, n);
        if (i >= 0) keep[i] = 1;
        p += n + (p[n] == ',');
    }
    uint32_t kept = 0;
    for (uint32_t i = 0; i < m->count; i++)
        if (keep[i]) m->items[kept++] = m->items[i];
    m->count = kept;
    return CLI_EXIT_OK;
}

static int wants_masks(const preview_request *r)
{
    return r->aov_all || r->aov_masks || r->aov_named_masks;
}

/* The masks --aov asks for, from the layers of compiler c (NULL: a .mtlb
 * block, which has none: an error unless they came with 'all'). */
static int pick_masks(preview_request *r, const mtl_compiler *c, const char *path)
{
    if (!c && (r->aov_masks || r->aov_named_masks))
        return cli_input_error("--aov mask: '%s' is a compiled block, which keeps no layers; "
                               "preview its .mtl source for the layer masks", path);
    if (!c) return CLI_EXIT_OK;
    int rc = name_layer_masks(c, &r->masks);
    if (rc == CLI_EXIT_OK && !r->aov_all && !r->aov_masks)
        rc = keep_named_masks(r->aov_text, &r->masks);
    r->opt.masks = r->masks.items;
    r->opt.mask_count = rc == CLI_EXIT_OK ? r->masks.count : 0;
    return rc;
}

/* The ball scene's block, and the layer masks --aov asks for. */
static int load_ball(const cli_args *args, const char *path, preview_request *r, block_list *l)
{
    mtl_block *b = next_block(l);
    if (!b) return cli_input_error("out of memory");
    mtl_compiler *c = NULL;
    int rc = cli_load_block_keep(args, path, b, wants_masks(r) ? &c : NULL);
    if (rc == CLI_EXIT_OK && r->opt.scene == MTL_PREVIEW_SCENE_HAIR && b->kind != MTL_BLOCK_HAIR)
        rc = cli_input_error("%s: surface '%s' is not hair; --scene hair renders a hair "
                             "material (a 'hair' block)", path, b->surface);
    if (rc == CLI_EXIT_OK && b->kind == MTL_BLOCK_HAIR && (r->opt.aov_lobes || wants_masks(r)))
        rc = cli_input_error("%s: surface '%s' is hair: the hair scene renders no --aov "
                             "images", path, b->surface);
    if (rc == CLI_EXIT_OK) l->count++;
    if (rc == CLI_EXIT_OK && wants_masks(r)) rc = pick_masks(r, c, path);
    mtl_compiler_destroy(&c);
    return rc;
}

static int load_blocks(const cli_args *args, preview_request *r, block_list *l)
{
    const char *path = args->files[0];
    if (r->opt.scene != MTL_PREVIEW_SCENE_GRID) return load_ball(args, path, r, l);
    if (strcmp(path, "stdlib") == 0 && access(path, F_OK) != 0) path = stdlib_folder(args);
    return is_folder(path) ? add_folder(args, path, l) : add_file_surfaces(args, path, l);
}

/* ------------------------------------------------------------ outputs -- */

/* The folder of `path` must exist and be writable, and path not a folder. */
static int check_output(const char *path, const char *what)
{
    char dir[4096];
    const char *slash = strrchr(path, '/');
    if (!path[0] || strlen(path) >= sizeof dir)
        return cli_input_error("%s: bad file name '%s'", what, path);
    if (!slash)
        snprintf(dir, sizeof dir, ".");
    else
        snprintf(dir, sizeof dir, "%.*s", slash == path ? 1 : (int)(slash - path), path);
    if (is_folder(path)) return cli_input_error("%s: '%s' is a folder", what, path);
    if (!is_folder(dir))
        return cli_input_error("%s: cannot write '%s': no folder '%s'", what, path, dir);
    if (access(dir, W_OK | X_OK) != 0)
        return cli_input_error("%s: cannot write '%s': the folder '%s' is not writable", what,
                               path, dir);
    return CLI_EXIT_OK;
}

/* OUT.png -> OUT.AOV.png (the AOV files written without --exr: OUT.diffuse.png,
 * OUT.mask.NAME.png). */
static void aov_path(const char *png, const char *lobe, char *out, size_t cap)
{
    const char *dot = strrchr(png, '.'), *slash = strrchr(png, '/');
    if (!dot || (slash && dot < slash)) dot = png + strlen(png);
    snprintf(out, cap, "%.*s.%s%s", (int)(dot - png), png, lobe, dot);
}

/* The files this run wrote, removed again when a later one fails. */
typedef struct written {
    char (*paths)[4096]; /* room for the two images and every AOV */
    int count;
} written;

static int record(written *w, const char *path, int rc, const mtl_error *err)
{
    if (rc != 0) {
        for (int i = 0; i < w->count; i++) unlink(w->paths[i]);
        return cli_input_error("%s", err->message[0] ? err->message : "cannot write the image");
    }
    snprintf(w->paths[w->count++], sizeof w->paths[0], "%s", path);
    return CLI_EXIT_OK;
}

/* One AOV file: a lobe's light through the view; a mask as raw data in
 * [0, 1], with no view (a mask is not a colour). */
static int write_aov_file(const mtl_preview_image *img, const mtl_preview_aov *aov,
                          const preview_request *r, const mtl_color_config *cfg,
                          const char *path, mtl_error *err)
{
    if (aov->kind == MTL_PREVIEW_AOV_MASK)
        return mtl_preview_write_data(img, aov->pixels, path, err);
    return mtl_preview_write_display(img, aov->pixels, cfg, r->display, r->view, path, err);
}

static int write_outputs(const mtl_preview_image *img, const preview_request *r,
                         const mtl_color_config *cfg)
{
    written w = {calloc(2 + (size_t)img->aov_count, sizeof *w.paths), 0};
    if (!w.paths) return cli_input_error("out of memory");
    mtl_error err = {{0}};
    int rc = CLI_EXIT_OK;
    if (r->png) {
        rc = record(&w, r->png, mtl_preview_write_display(img, NULL, cfg, r->display, r->view,
                                                          r->png, &err), &err);
        for (uint32_t i = 0; rc == CLI_EXIT_OK && !r->exr && i < img->aov_count; i++) {
            char path[4096];
            aov_path(r->png, img->aovs[i].name, path, sizeof path);
            rc = record(&w, path, write_aov_file(img, &img->aovs[i], r, cfg, path, &err), &err);
        }
    }
    if (rc == CLI_EXIT_OK && r->exr)
        rc = record(&w, r->exr, mtl_preview_write_exr(img, r->exr, &err), &err);
    free(w.paths);
    return rc;
}

/* Everything that can be checked before rendering: the view, the output
 * folders and the AOV file names. */
static int check_before_render(const preview_request *r, const mtl_color_config *cfg)
{
    mtl_error err = {{0}};
    float probe[3] = {0.18f, 0.18f, 0.18f};
    if (r->png && mtl_color_to_display(cfg, r->display, r->view, probe, 1, &err) != 0)
        return cli_input_error("--view %s/%s: %s", r->display, r->view, err.message);
    if (r->png && check_output(r->png, "-o") != CLI_EXIT_OK) return CLI_EXIT_INPUT;
    if (r->exr && check_output(r->exr, "--exr") != CLI_EXIT_OK) return CLI_EXIT_INPUT;
    return CLI_EXIT_OK;
}

/* ----------------------------------------------------- progress, Ctrl-C -- */

static volatile sig_atomic_t interrupted;

static void on_interrupt(int sig)
{
    (void)sig;
    interrupted = 1;
}

static void catch_interrupt(struct sigaction *old)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_interrupt;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, old);
}

/* Redraw the bar when the percentage changes; called under the renderer's lock. */
static void draw_progress(void *user, uint32_t done, uint32_t total)
{
    int *last = user;
    int percent = total ? (int)(100.0 * done / total) : 100;
    if (percent == *last) return;
    *last = percent;
    int filled = percent * PROGRESS_WIDTH / 100;
    fprintf(stderr, "\rmtl: rendering [%.*s%*s] %3d%%", filled,
            "########################################", PROGRESS_WIDTH - filled, "", percent);
    fflush(stderr);
}

static void report_speed(const mtl_preview_image *img)
{
    double rate = img->seconds > 0 ? (double)img->camera_samples / img->seconds : 0;
    fprintf(stderr, "mtl: %ux%u, %u spp, %u thread%s: %.2f s, %.3g M camera samples/s\n",
            img->width, img->height, img->spp, img->threads, img->threads == 1 ? "" : "s",
            img->seconds, rate / 1e6);
    if (img->invalid_samples)
        fprintf(stderr, "mtl: warning: %llu paths gave NaN, infinite or negative radiance "
                        "(counted as black)\n",
                (unsigned long long)img->invalid_samples);
}

/* ------------------------------------------------------------ command -- */

static void aov_all_lobes(const block_list *l, preview_request *r)
{
    for (uint32_t i = 0; r->aov_all && i < l->count; i++)
        r->opt.aov_lobes |= l->blocks[i].active_lobes & ((1u << MTL_LOBE_REAL_COUNT) - 1u);
}

/* ----------------------------------------------------------- textures -- */

/* The texture system of a preview and one binding per block that reads
 * textures (mtl_texture_bind: a block's texture indices are its own). */
typedef struct preview_textures {
    mtl_texture_system *system;            /* NULL: no block reads textures */
    mtl_texture_binding *bindings;         /* per block */
    const mtl_texture_sampler **samplers;  /* per block: &bindings[i].sampler, or NULL */
} preview_textures;

/* Print the texture system's queued warnings, each once. */
static void print_texture_warnings(mtl_texture_system *ts)
{
    mtl_error w;
    while (mtl_texture_system_take_warning(ts, &w))
        fprintf(stderr, "mtl: warning: %s\n", w.message);
}

/* Without a texture system, every texture reads the error value: say so
 * once per block. */
static void warn_no_textures(const block_list *l, const char *why)
{
    for (uint32_t i = 0; i < l->count; i++) {
        uint32_t n = l->blocks[i].program.texture_count;
        if (n)
            fprintf(stderr, "mtl: warning: '%s' reads %u texture%s and no texture system is "
                    "available (%s): texture colours render magenta (1, 0, 1) and texture "
                    "channels 1\n", l->blocks[i].surface, n, n == 1 ? "" : "s", why);
    }
}

/* One texture system when any block reads textures, a binding per block;
 * the files that cannot be opened are warned about here, once each. */
static int bind_textures(const block_list *l, preview_textures *t)
{
    memset(t, 0, sizeof *t);
    uint32_t any = 0;
    for (uint32_t i = 0; i < l->count; i++) any |= l->blocks[i].program.texture_count;
    if (!any) return CLI_EXIT_OK;
    t->bindings = calloc(l->count, sizeof *t->bindings);
    t->samplers = calloc(l->count, sizeof *t->samplers);
    if (!t->bindings || !t->samplers) return cli_input_error("out of memory");
    mtl_error err = {{0}};
    t->system = mtl_texture_system_create(NULL, &err);
    if (!t->system) {
        warn_no_textures(l, err.message);
        return CLI_EXIT_OK;
    }
    for (uint32_t i = 0; i < l->count; i++) {
        if (!l->blocks[i].program.texture_count) continue;
        (void)mtl_texture_bind(t->system, &l->blocks[i], &t->bindings[i], &err);
        t->samplers[i] = &t->bindings[i].sampler;
    }
    print_texture_warnings(t->system);
    return CLI_EXIT_OK;
}

static void free_textures(preview_textures *t)
{
    mtl_texture_system_destroy(t->system);
    free(t->bindings), free(t->samplers);
    memset(t, 0, sizeof *t);
}

static int render_and_write(preview_request *r, const block_list *l, const mtl_color_config *cfg)
{
    const mtl_block **ptrs = malloc(l->count * sizeof *ptrs);
    const char **labels = malloc(l->count * sizeof *labels);
    preview_textures tex = {NULL, NULL, NULL};
    int rc = !ptrs || !labels ? cli_input_error("out of memory") : bind_textures(l, &tex);
    if (rc != CLI_EXIT_OK) {
        free(ptrs), free(labels), free_textures(&tex);
        return rc;
    }
    for (uint32_t i = 0; i < l->count; i++)
        ptrs[i] = &l->blocks[i], labels[i] = l->blocks[i].surface;
    int last_percent = -1, tty = isatty(2);
    r->opt.labels = labels;
    r->opt.block_textures = tex.samplers;
    r->opt.cancel = &interrupted;
    r->opt.progress = tty ? draw_progress : NULL;
    r->opt.progress_user = &last_percent;
    struct sigaction old;
    catch_interrupt(&old);
    mtl_preview_image img;
    mtl_error err = {{0}};
    rc = mtl_preview_render(ptrs, l->count, &r->opt, &img, &err);
    sigaction(SIGINT, &old, NULL);
    if (tty && r->opt.progress) fprintf(stderr, "\r%*s\r", PROGRESS_WIDTH + 24, "");
    free(ptrs), free(labels);
    if (tex.system) print_texture_warnings(tex.system); /* lookups that failed while rendering */
    free_textures(&tex);
    r->opt.block_textures = NULL;
    if (rc == MTL_PREVIEW_CANCELLED) {
        fputs("mtl: interrupted; nothing written\n", stderr);
        return CLI_EXIT_INTERRUPTED;
    }
    if (rc != 0) return cli_input_error("%s", err.message[0] ? err.message : "render failed");
    report_speed(&img);
    rc = write_outputs(&img, r, cfg);
    mtl_preview_image_free(&img);
    return rc;
}

/* `mtl preview FILE -o OUT.png`: see the command's help in main.c. */
int cli_run_preview(const cli_command *cmd, const cli_args *args)
{
    preview_request r;
    int rc = parse_request(cmd, args, &r);
    if (rc != CLI_EXIT_OK) return rc;
    mtl_color_config *cfg = NULL;
    mtl_error err = {{0}};
    if (r.png && mtl_color_config_create(NULL, &cfg, &err) != 0)
        return cli_input_error("%s", err.message);
    block_list l = {NULL, 0, 0};
    rc = check_before_render(&r, cfg);
    if (rc == CLI_EXIT_OK) rc = load_blocks(args, &r, &l);
    if (rc == CLI_EXIT_OK) {
        aov_all_lobes(&l, &r);
        rc = render_and_write(&r, &l, cfg);
    }
    free(l.blocks);
    free_masks(&r.masks);
    mtl_color_config_destroy(&cfg);
    return rc;
}
