/*
 * compiler/src/compiler.c - the compile context: options, loading files and
 * their imports (search order, de-duplication, cycles), the material table,
 * did-you-mean suggestions, and the public entry points.
 */
#define _XOPEN_SOURCE 700 /* realpath */
#include <errno.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "internal.h"
#include "mtl/suggest.h"

/* Deepest import chain followed before it is called a runaway, and the most
 * distinct files one compile loads: bounds on the memory and time an import
 * graph can take (mtl/compiler.h). */
#define IMPORT_MAX_DEPTH MTL_COMPILE_MAX_IMPORT_DEPTH
#define IMPORT_MAX_FILES MTL_COMPILE_MAX_FILES

static const char *stdlib_dir(mtl_compiler *c);

static char *dup_string(const char *s)
{
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

static int copy_options(mtl_compiler *c, const mtl_compile_options *opt)
{
    if (opt) c->opt = *opt;
    c->opt.import_dirs = NULL;
    c->opt.sandbox_dirs = NULL; /* canonicalised by sandbox_init, then not kept */
    if (opt) c->opt.sandbox_dirs = opt->sandbox_dirs;
    if (opt && opt->import_dir_count) {
        c->import_dirs = calloc(opt->import_dir_count, sizeof(char *));
        if (!c->import_dirs) return -1;
        for (uint32_t i = 0; i < opt->import_dir_count; i++)
            if (!(c->import_dirs[i] = dup_string(opt->import_dirs[i]))) return -1;
    }
    c->stdlib_dir = dup_string(opt ? opt->stdlib_dir : NULL);
    c->ocio_config = dup_string(opt ? opt->ocio_config : NULL);
    return 0;
}

/* A new compiler, or NULL when out of memory. */
mtl_compiler *mtl_compiler_create(const mtl_compile_options *opt)
{
    mtl_compiler *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    if (copy_options(c, opt) != 0 || sandbox_init(c, stdlib_dir(c)) != 0) {
        mtl_compiler_destroy(&c);
        return NULL;
    }
    c->opt.sandbox_dirs = NULL;
    c->diags.max_errors = c->opt.max_errors;
    c->main_file = -1;
    return c;
}

static void free_files(mtl_compiler *c)
{
    for (uint32_t i = 0; i < c->file_count; i++) free(c->files[i].real_path);
    free(c->files);
    c->files = NULL;
    c->file_count = c->file_capacity = 0;
    free(c->materials);
    c->materials = NULL;
    c->material_slots = c->material_count = 0;
}

/* Forget everything of the previous compile; options and the colour config stay. */
void mtl_compiler_reset(mtl_compiler *c)
{
    if (!c) return;
    free_files(c);
    mtl_arena_free(&c->arena);
    mtl_sources_free(&c->sources);
    mtl_diags_free(&c->diags);
    c->diags.max_errors = c->opt.max_errors;
    c->main_file = -1;
    c->quiet_warnings = 0;
    c->layers = NULL;
    c->layer_count = 0;
    c->ir = NULL;
    c->texture_count = 0;
}

/* Free the compiler and NULL the handle. */
void mtl_compiler_destroy(mtl_compiler **cp)
{
    if (!cp || !*cp) return;
    mtl_compiler *c = *cp;
    mtl_compiler_reset(c);
    if (c->import_dirs)
        for (uint32_t i = 0; i < c->opt.import_dir_count; i++) free(c->import_dirs[i]);
    free(c->import_dirs);
    free(c->stdlib_dir);
    free(c->ocio_config);
    sandbox_free(c);
    mtl_color_config_destroy(&c->color);
    free(c);
    *cp = NULL;
}

const mtl_diags *mtl_compiler_diags(const mtl_compiler *c) { return &c->diags; }
const mtl_sources *mtl_compiler_sources(const mtl_compiler *c) { return &c->sources; }

/* ------------------------------------------------------- suggestions -- */

/* The candidate closest to word, or NULL when none is close (mtl_suggest). */
const char *compiler_suggest(const char *word, uint32_t len, const char *const *candidates,
                             uint32_t count)
{
    return mtl_suggest(word, len, candidates, count);
}

/* ----------------------------------------------------- material table -- */

static uint32_t hash_name(const char *s, uint32_t len)
{
    uint32_t h = 2166136261u;
    for (uint32_t i = 0; i < len; i++) h = (h ^ (unsigned char)s[i]) * 16777619u;
    return h;
}

static int table_grow(mtl_compiler *c)
{
    uint32_t slots = c->material_slots ? c->material_slots * 2 : 64;
    material_sym **t = calloc(slots, sizeof *t);
    if (!t) return -1;
    for (uint32_t i = 0; i < c->material_slots; i++) {
        material_sym *m = c->materials[i];
        if (!m) continue;
        uint32_t h = hash_name(m->decl->name.text, m->decl->name.length) & (slots - 1);
        while (t[h]) h = (h + 1) & (slots - 1);
        t[h] = m;
    }
    free(c->materials);
    c->materials = t;
    c->material_slots = slots;
    return 0;
}

/* The material called name, or NULL. */
material_sym *compiler_find_material(mtl_compiler *c, const char *name, uint32_t len)
{
    if (!c->material_slots) return NULL;
    uint32_t h = hash_name(name, len) & (c->material_slots - 1);
    for (material_sym *m; (m = c->materials[h]); h = (h + 1) & (c->material_slots - 1))
        if (m->decl->name.length == len && memcmp(m->decl->name.text, name, len) == 0) return m;
    return NULL;
}

/* The known material name closest to `name`, or NULL. */
const char *compiler_suggest_material(mtl_compiler *c, const char *name, uint32_t len)
{
    const char *best = NULL;
    for (uint32_t i = 0; i < c->material_slots; i++) {
        material_sym *m = c->materials[i];
        if (!m) continue;
        const char *cand = m->decl->name.text;
        const char *pick = mtl_suggest(name, len, &cand, 1);
        if (pick && (!best || mtl_edit_distance(name, len, pick, (uint32_t)strlen(pick)) <
                                  mtl_edit_distance(name, len, best, (uint32_t)strlen(best))))
            best = pick;
    }
    return best;
}

static int register_material(mtl_compiler *c, const mtl_material_decl *d)
{
    material_sym *old = compiler_find_material(c, d->name.text, d->name.length);
    if (old) {
        mtl_diag *g = mtl_diag_report(&c->diags, MTL_SEV_ERROR, d->name.span,
                                      "duplicate definition of material '%s'", d->name.text);
        mtl_diag_note_add(g, old->decl->name.span, "'%s' was first defined here", d->name.text);
        return -1;
    }
    if ((c->material_count + 1) * 2 > c->material_slots && table_grow(c) != 0) return -1;
    material_sym *m = mtl_arena_alloc(&c->arena, sizeof *m);
    if (!m) return -1;
    m->decl = d;
    uint32_t h = hash_name(d->name.text, d->name.length) & (c->material_slots - 1);
    while (c->materials[h]) h = (h + 1) & (c->material_slots - 1);
    c->materials[h] = m;
    c->material_count++;
    return 0;
}

/* ------------------------------------------------------ loading files -- */

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int dir_exists(const char *path)
{
    struct stat st;
    return path && stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static const char *stdlib_dir(mtl_compiler *c)
{
    if (c->stdlib_dir) return c->stdlib_dir;
    const char *env = getenv("MTL_STDLIB_DIR");
    if (env && *env) return env;
    if (dir_exists(MTL_DATA_DIR "/stdlib")) return MTL_DATA_DIR "/stdlib";
    return MTL_SOURCE_DIR "/stdlib_materials";
}

/* dir + "/" + name into the arena ("name" alone when dir is empty). */
static char *join_path(mtl_compiler *c, const char *dir, size_t dir_len, const char *name)
{
    size_t nl = strlen(name);
    char *p = mtl_arena_alloc(&c->arena, dir_len + nl + 2);
    if (!p) return NULL;
    if (dir_len) {
        memcpy(p, dir, dir_len);
        p[dir_len] = '/';
        memcpy(p + dir_len + 1, name, nl + 1);
    } else {
        memcpy(p, name, nl + 1);
    }
    return p;
}

/* Resolve an import path: the importing file's folder, then -I folders, then
 * the stdlib folder. Returns the path to open, or NULL when none exists. */
static char *resolve_import(mtl_compiler *c, const char *from_path, const char *name)
{
    if (name[0] == '/') return file_exists(name) ? join_path(c, "", 0, name) : NULL;
    const char *slash = strrchr(from_path, '/');
    char *p = join_path(c, from_path, slash ? (size_t)(slash - from_path) : 0, name);
    if (p && file_exists(p)) return p;
    for (uint32_t i = 0; i < c->opt.import_dir_count; i++) {
        p = join_path(c, c->import_dirs[i], strlen(c->import_dirs[i]), name);
        if (p && file_exists(p)) return p;
    }
    const char *lib = stdlib_dir(c);
    p = join_path(c, lib, strlen(lib), name);
    return p && file_exists(p) ? p : NULL;
}

/* resolve_import with a sandbox: the same folders in the same order, each
 * looked into by sandbox_resolve, so nothing outside the sandbox is ever
 * asked about. The first folder where the path leads outside ends the search
 * with an error (*refused = 1): which file is used never depends on what
 * exists outside. Returns the canonical path, or NULL. */
static char *resolve_import_sandboxed(mtl_compiler *c, const char *from_path,
                                      const mtl_import *imp, int *refused)
{
    const char *name = imp->path;
    char *real = NULL;
    int r;
    *refused = 0;
    if (name[0] == '/') {
        r = sandbox_resolve(c, imp->path_span, "import", name, NULL, &real);
    } else {
        const char *slash = strrchr(from_path, '/');
        char *here = join_path(c, "", 0, from_path);
        if (!here) return NULL;
        if (slash) here[slash == from_path ? 1 : slash - from_path] = '\0';
        else here[0] = '\0';
        r = sandbox_resolve(c, imp->path_span, "import", name, here, &real);
        for (uint32_t i = 0; r == 0 && i < c->opt.import_dir_count; i++)
            r = sandbox_resolve(c, imp->path_span, "import", name, c->import_dirs[i], &real);
        if (r == 0) r = sandbox_resolve(c, imp->path_span, "import", name, stdlib_dir(c), &real);
    }
    if (r < 0) *refused = 1;
    if (r <= 0) return NULL;
    char *kept = join_path(c, "", 0, real);
    free(real);
    return kept;
}

static int find_loaded(const mtl_compiler *c, const char *real_path)
{
    for (uint32_t i = 0; i < c->file_count; i++)
        if (strcmp(c->files[i].real_path, real_path) == 0) return (int)i;
    return -1;
}

static int push_file(mtl_compiler *c, const char *real_path, uint32_t source)
{
    if (c->file_count == c->file_capacity) {
        uint32_t cap = c->file_capacity ? c->file_capacity * 2 : 8;
        loaded_file *f = realloc(c->files, cap * sizeof *f);
        if (!f) return -1;
        c->files = f;
        c->file_capacity = cap;
    }
    loaded_file *f = &c->files[c->file_count];
    memset(f, 0, sizeof *f);
    if (!(f->real_path = dup_string(real_path))) return -1;
    f->source = source;
    f->in_progress = 1;
    return (int)c->file_count++;
}

static void report_cycle(mtl_compiler *c, const mtl_import *imp, int target)
{
    char chain[MTL_DIAG_MESSAGE_MAX - 32];
    size_t n = 0;
    chain[0] = 0;
    for (uint32_t i = (uint32_t)target; i < c->file_count; i++) {
        if (!c->files[i].in_progress) continue;
        const char *p = c->sources.items[c->files[i].source].path;
        int w = snprintf(chain + n, sizeof chain - n, "%s -> ", p);
        if (w < 0 || (size_t)w >= sizeof chain - n) break;
        n += (size_t)w;
    }
    mtl_diag_report(&c->diags, MTL_SEV_ERROR, imp->path_span, "import cycle: %s%s", chain,
                    c->sources.items[c->files[target].source].path);
}

static int load_file(mtl_compiler *c, const char *path, const mtl_import *from, int depth);

static int load_imports(mtl_compiler *c, int index, int depth)
{
    const mtl_file *ast = c->files[index].ast;
    const char *path = c->sources.items[c->files[index].source].path;
    int status = 0;
    for (uint32_t i = 0; i < ast->import_count; i++) {
        const mtl_import *imp = &ast->imports[i];
        int refused = 0;
        char *resolved = c->sandbox_root_count
                             ? resolve_import_sandboxed(c, path, imp, &refused)
                             : resolve_import(c, path, imp->path);
        if (refused) {
            status = -1;
            continue;
        }
        if (!resolved) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, imp->path_span,
                            "import '%s' not found (searched next to '%s', the -I folders "
                            "and the stdlib folder)", imp->path, path);
            status = -1;
            continue;
        }
        if (load_file(c, resolved, imp, depth + 1) < 0) status = -1;
    }
    return status;
}

static int register_file_materials(mtl_compiler *c, const mtl_file *ast)
{
    int status = 0;
    for (uint32_t i = 0; i < ast->material_count; i++)
        if (register_material(c, &ast->materials[i]) != 0) status = -1;
    return status;
}

static int read_source(mtl_compiler *c, const char *path, const mtl_import *from)
{
    char err[MTL_ERROR_MAX];
    int id = mtl_sources_load(&c->sources, path, err, sizeof err);
    if (id >= 0) return id;
    if (from)
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, from->path_span, "%s", err);
    else
        mtl_diag_report_nospan(&c->diags, MTL_SEV_ERROR, "%s", err);
    return -1;
}

/* Parse source `source` (known as real_path), then, depth first, everything
 * it imports; register its materials. Returns the file's index, or -1 when it
 * or an import failed (the file stays loaded). */
static int load_source(mtl_compiler *c, const char *real_path, uint32_t source, int depth)
{
    int index = push_file(c, real_path, source);
    if (index < 0) return -1;
    mtl_file *ast = mtl_parse(&c->arena, &c->sources, source, &c->diags);
    if (!ast) return -1;
    c->files[index].ast = ast;
    int status = load_imports(c, index, depth);
    if (register_file_materials(c, ast) != 0) status = -1;
    c->files[index].in_progress = 0;
    return status == 0 ? index : -1;
}

/* Load `path` and, depth first, everything it imports; register its
 * materials. Returns the file's index, or -1 when it could not be loaded. */
static int load_file(mtl_compiler *c, const char *path, const mtl_import *from, int depth)
{
    char real[PATH_MAX];
    if (!realpath(path, real)) snprintf(real, sizeof real, "%s", path);
    int known = find_loaded(c, real);
    if (known >= 0) {
        if (c->files[known].in_progress && from) {
            report_cycle(c, from, known);
            return -1;
        }
        return known;
    }
    if (from && c->file_count >= IMPORT_MAX_FILES) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, from->path_span,
                        "too many files imported (limit %d per compile)", IMPORT_MAX_FILES);
        return -1;
    }
    if (depth > IMPORT_MAX_DEPTH) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, from->path_span,
                        "imports nested too deeply (limit %d)", IMPORT_MAX_DEPTH);
        return -1;
    }
    int source = read_source(c, path, from);
    if (source < 0) return -1;
    return load_source(c, real, (uint32_t)source, depth);
}

/* ------------------------------------------------------ entry points -- */

static void report_oom(mtl_compiler *c)
{
    mtl_diag_report_nospan(&c->diags, MTL_SEV_ERROR, "out of memory");
}

/* After the main file (always the first loaded) and its imports: check every
 * material of every file. Returns 0 when there were no errors. */
static int resolve_loaded(mtl_compiler *c)
{
    if (c->file_count == 0) return -1;
    c->main_file = 0;
    for (uint32_t i = 0; i < c->file_count; i++)
        if (c->files[i].ast) resolve_file_materials(c, c->files[i].ast);
    if (c->diags.out_of_memory) report_oom(c);
    return c->diags.errors ? -1 : 0;
}

static int load_main(mtl_compiler *c, const char *path)
{
    mtl_compiler_reset(c);
    load_file(c, path, NULL, 0);
    return resolve_loaded(c);
}

static const mtl_file *main_ast(const mtl_compiler *c)
{
    return c->main_file >= 0 ? c->files[c->main_file].ast : NULL;
}

/* A one-layer surface of the file's single material, in the arena. */
static const mtl_surface_decl *implicit_surface(mtl_compiler *c, const mtl_file *f)
{
    if (f->material_count != 1) {
        mtl_span at = {f->source, 0, 0};
        if (f->material_count == 0)
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, at, "nothing to compile: the file "
                            "defines no surface and no material");
        else
            mtl_diag_report(&c->diags, MTL_SEV_ERROR, at, "the file defines %u materials and "
                            "no surface: add a surface that stacks them", f->material_count);
        return NULL;
    }
    mtl_surface_decl *s = mtl_arena_alloc(&c->arena, sizeof *s);
    mtl_layer *l = mtl_arena_alloc(&c->arena, sizeof *l);
    if (!s || !l) return NULL;
    const mtl_material_decl *m = &f->materials[0];
    l->span = m->name.span;
    l->material = m->name;
    s->span = m->span;
    s->name = m->name;
    s->layers = l;
    s->layer_count = 1;
    return s;
}

static const mtl_surface_decl *pick_surface(mtl_compiler *c, const char *name)
{
    const mtl_file *f = main_ast(c);
    if (!f) return NULL;
    if (!name) return f->surface_count ? &f->surfaces[0] : implicit_surface(c, f);
    for (uint32_t i = 0; i < f->surface_count; i++)
        if (strcmp(f->surfaces[i].name.text, name) == 0) return &f->surfaces[i];
    const char *cands[64];
    uint32_t n = 0;
    for (uint32_t i = 0; i < f->surface_count && n < 64; i++) cands[n++] = f->surfaces[i].name.text;
    const char *hint = compiler_suggest(name, (uint32_t)strlen(name), cands, n);
    mtl_diag_report_nospan(&c->diags, MTL_SEV_ERROR, "no surface '%s' in '%s'%s%s%s", name,
                           c->sources.items[f->source].path, hint ? "; did you mean '" : "",
                           hint ? hint : "", hint ? "'?" : "");
    return NULL;
}

static int finish(mtl_compiler *c)
{
    if (c->diags.out_of_memory) report_oom(c);
    if (c->opt.warnings_as_errors && c->diags.warnings) return -1;
    return c->diags.errors ? -1 : 0;
}

/* Lower s into *out; the layers stay recorded only when the compile succeeds. */
static int compile_surface(mtl_compiler *c, const mtl_surface_decl *s, mtl_block *out)
{
    if (lower_surface(c, s, out) == 0 && finish(c) == 0) return 0;
    c->layers = NULL;
    c->layer_count = 0;
    return -1;
}

/* Compile one surface of the file at `path`. */
int mtl_compiler_compile(mtl_compiler *c, const char *path, const char *surface, mtl_block *out)
{
    if (load_main(c, path) != 0 && main_ast(c) == NULL) return -1;
    const mtl_surface_decl *s = pick_surface(c, surface);
    if (!s || c->diags.errors) return -1;
    return compile_surface(c, s, out);
}

/* Check the file at `path`: every surface, or its single material. */
int mtl_compiler_check(mtl_compiler *c, const char *path)
{
    load_main(c, path);
    const mtl_file *f = main_ast(c);
    if (!f || c->diags.errors) return -1;
    mtl_block *scratch = malloc(sizeof *scratch);
    if (!scratch) return -1;
    if (f->surface_count == 0) {
        const mtl_surface_decl *s = implicit_surface(c, f);
        if (s) lower_surface(c, s, scratch);
    }
    for (uint32_t i = 0; i < f->surface_count; i++) lower_surface(c, &f->surfaces[i], scratch);
    free(scratch);
    c->layers = NULL;
    c->layer_count = 0;
    return finish(c);
}

/* Compile text in memory under the name `name`. */
int mtl_compiler_compile_text(mtl_compiler *c, const char *name, const char *text,
                              size_t length, const char *surface, mtl_block *out)
{
    mtl_compiler_reset(c);
    if (length > MTL_SOURCE_MAX_BYTES) {
        mtl_diag_report_nospan(&c->diags, MTL_SEV_ERROR, "'%s' is %zu bytes; the limit is %u",
                               name, length, MTL_SOURCE_MAX_BYTES);
        return -1;
    }
    int source = mtl_sources_add(&c->sources, name, text, length);
    if (source >= 0) load_source(c, name, (uint32_t)source, 0);
    if (source < 0 || c->file_count == 0 || !c->files[0].ast) {
        report_oom(c);
        return -1;
    }
    const mtl_surface_decl *s = resolve_loaded(c) != 0 ? NULL : pick_surface(c, surface);
    if (!s || c->diags.errors) return -1;
    return compile_surface(c, s, out);
}

/* The main file's surface called name, or NULL. */
const mtl_surface_decl *compiler_find_surface(const mtl_compiler *c, const char *name,
                                              uint32_t len)
{
    const mtl_file *f = main_ast(c);
    for (uint32_t i = 0; f && i < f->surface_count; i++)
        if (f->surfaces[i].name.length == len && memcmp(f->surfaces[i].name.text, name, len) == 0)
            return &f->surfaces[i];
    return NULL;
}

/* Surfaces of the main file. */
uint32_t mtl_compiler_surface_count(const mtl_compiler *c)
{
    const mtl_file *f = main_ast(c);
    return f ? f->surface_count : 0;
}

const char *mtl_compiler_surface_name(const mtl_compiler *c, uint32_t index)
{
    const mtl_file *f = main_ast(c);
    return f && index < f->surface_count ? f->surfaces[index].name.text : NULL;
}

/* Layers of the last compiled surface, bottom to top. */
uint32_t mtl_compiler_layer_count(const mtl_compiler *c) { return c ? c->layer_count : 0; }

int mtl_compiler_layer_info(const mtl_compiler *c, uint32_t index, mtl_layer_info *out)
{
    if (!c || index >= c->layer_count || !out) return -1;
    *out = c->layers[index];
    return 0;
}
