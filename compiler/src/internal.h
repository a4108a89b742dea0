/*
 * compiler/src/internal.h - shared state of the compiler's phases.
 *
 * compiler.c loads files and imports, resolve.c checks material definitions
 * against the schema, eval.c folds expressions to constants, lower.c flattens a
 * surface's layer stack into one block by per-lobe "over".
 */
#ifndef MTL_COMPILER_INTERNAL_H
#define MTL_COMPILER_INTERNAL_H

#include "mtl/block.h"
#include "mtl/color.h"
#include "mtl/compiler.h"
#include "mtl/lang.h"
#include "mtl/schema.h"

/* Type of a folded value. */
typedef enum value_type {
    VALUE_ERROR,  /* evaluation failed; a diagnostic was reported */
    VALUE_FLOAT,
    VALUE_COLOR,
    VALUE_WORD,   /* an enum word */
    VALUE_STRING,
    VALUE_VEC2    /* a 2-vector: uv and arithmetic on it */
} value_type;

/* A folded value. A channel is a constant, or (node[i] != 0) a node of the
 * pattern IR: it varies per shading point. A float keeps all three channels
 * equal, so that it promotes to a grey colour by channel. */
typedef struct value {
    value_type type;
    double v[3];       /* FLOAT: v[0] (= v[1] = v[2]); COLOR: all three; VEC2: v[0], v[1] */
    uint32_t node[3];  /* per channel: 0, the constant v[i]; else its pattern IR node */
    const char *text;  /* WORD / STRING: the text (not NUL-terminated for words) */
    uint32_t length;
} value;

/* One scalar of the pattern IR: the constant k when node is 0, else a node. */
typedef struct sym {
    uint32_t node;
    double k;
} sym;

typedef struct pattern_ir pattern_ir;

/* A texture the compile reads (texture() in .mtl). */
typedef struct compile_texture {
    const char *path;       /* resolved path, NUL-terminated (arena) */
    const char *colorspace; /* OCIO colour space of its colour channels */
    uint32_t channels;      /* channels of the image file, 1..MTL_PROGRAM_MAX_TEXTURE_CHANNELS */
} compile_texture;

/* What an expression is expected to produce, for enum words and messages. */
typedef struct expect {
    value_type type;         /* VALUE_FLOAT, VALUE_COLOR (accepts float), VALUE_WORD */
    mtl_enumset schema_set;  /* WORD from a schema enum, or MTL_ENUMSET_NONE */
    const mtl_param_decl *param; /* WORD from a material's enum param, or NULL */
} expect;

/* Values of one material instance's parameters (overrides applied). */
typedef struct param_env {
    const mtl_material_decl *material;
    value *values; /* one per material->params */
} param_env;

/* The documented range of a material parameter. */
typedef struct param_range {
    int present;
    double lo, hi;
} param_range;

/* A material definition known to the compile. */
typedef struct material_sym {
    const mtl_material_decl *decl;
    int checked;   /* resolve_material ran */
    int ok;        /* no errors in the definition */
    /* index of the lobe block per lobe, -1 when the material does not speak for it */
    int lobe_block[MTL_LOBE_COUNT];
    /* the binding of each schema parameter, NULL when unbound */
    const mtl_binding *binding[MTL_PARAM_COUNT];
    /* the per-lobe `presence` binding, NULL when unbound (presence 1) */
    const mtl_binding *presence[MTL_LOBE_COUNT];
    /* the per-lobe `...BumpToRoughness = b2r(...)` binding of a specular lobe,
       NULL when unbound (flat: every slope moment 0) */
    const mtl_binding *bump[MTL_LOBE_COUNT];
    value *defaults;     /* folded default of every material param */
    param_range *ranges; /* documented range of every material param */
} material_sym;

/* A loaded file. */
typedef struct loaded_file {
    char *real_path;   /* canonical path, for de-duplication and cycles */
    uint32_t source;
    mtl_file *ast;
    int in_progress;   /* on the import stack */
} loaded_file;

struct mtl_compiler {
    mtl_compile_options opt;
    char **import_dirs;  /* copies of opt.import_dirs */
    char **sandbox_roots; /* canonical opt.sandbox_dirs (NULL: does not exist), then the
                             canonical stdlib folder; sandbox_root_count of them */
    uint32_t sandbox_root_count; /* 0: no sandbox */
    char *stdlib_dir;
    char *ocio_config;
    mtl_arena arena;
    mtl_sources sources;
    mtl_diags diags;
    mtl_color_config *color;  /* created on first srgb() */
    int color_failed;
    loaded_file *files;
    uint32_t file_count, file_capacity;
    material_sym **materials; /* hash table by name, open addressing */
    uint32_t material_slots, material_count;
    int main_file;            /* index in files, -1 before a load */
    uint32_t quiet_warnings;  /* > 0: warnings are not reported (definition checks) */
    pattern_ir *ir;           /* what varies per point, made on first use (arena) */
    compile_texture textures[MTL_PROGRAM_MAX_TEXTURES]; /* texture() files of this compile */
    uint32_t texture_count;
    mtl_span surface_span;    /* name of the surface being lowered: where errors about
                                 its block as a whole (program limits) point */
    mtl_layer_info *layers;   /* of the last compiled surface, bottom to top (arena) */
    uint32_t layer_count;     /* 0: none (before a compile, after a failed one) */
};

/* compiler.c */
material_sym *compiler_find_material(mtl_compiler *c, const char *name, uint32_t len);
const char *compiler_suggest(const char *word, uint32_t len, const char *const *candidates,
                             uint32_t count);
const char *compiler_suggest_material(mtl_compiler *c, const char *name, uint32_t len);
const mtl_surface_decl *compiler_find_surface(const mtl_compiler *c, const char *name,
                                              uint32_t len);

/* sandbox.c: containment of imports and textures (mtl_compile_options). */
int sandbox_init(mtl_compiler *c, const char *stdlib);
void sandbox_free(mtl_compiler *c);
/* With a sandbox: look for `name` (as written) in `folder` (NULL or "": the
 * current folder; unused for an absolute name) by sandbox_walk. 1: found,
 * *real is its canonical path (free it); 0: not there, and looking never left
 * the sandbox; -1: the path leads outside, after an error at `span` that says
 * how (an absolute path, '..', a symbolic link, or the search folder) and
 * where. `what` is "import" or "texture". */
int sandbox_resolve(mtl_compiler *c, mtl_span span, const char *what, const char *name,
                    const char *folder, char **real);

/* limits.c: the counts of mtl/compiler.h (MTL_COMPILE_MAX_*); 0, or -1 after
 * an error at the first item past a limit. */
int limits_check_material(mtl_compiler *c, const mtl_material_decl *m);
int limits_check_surface(mtl_compiler *c, const mtl_surface_decl *s);

/* resolve.c */
int resolve_material(mtl_compiler *c, material_sym *m);
int resolve_file_materials(mtl_compiler *c, const mtl_file *f);

/* eval.c */
value eval_expr(mtl_compiler *c, const mtl_expr *e, const param_env *env, expect want);
int eval_to_schema(mtl_compiler *c, const mtl_expr *e, const param_env *env, mtl_param_id id,
                   sym out[3]);
int eval_unit(mtl_compiler *c, const mtl_expr *e, const param_env *env, const char *what,
              sym *out);
int value_varies(const value *v);

/* texture.c: texture("file", ...) as a varying float or colour. */
value eval_texture(mtl_compiler *c, const mtl_expr *e, const param_env *env);
/* texture.c: the value of a `...BumpToRoughness` binding, b2r("map", scale:,
 * offset:), as the five slope moments out[MTL_BUMP_MOMENTS] it reads; 0, or
 * -1 after a diagnostic (not a b2r() call, a missing file, a map that does
 * not have 5 channels). */
int eval_b2r(mtl_compiler *c, const mtl_expr *e, const param_env *env, sym out[]);
/* texture.c: the binding name of lobe's slope-moment map
 * ("specularBumpToRoughness"), or NULL when the lobe has none. */
const char *bump_binding_name(mtl_lobe lobe);
int coerce_param(mtl_compiler *c, value v, const mtl_param_decl *p, const param_range *r,
                 mtl_span span, value *out);
int env_build(mtl_compiler *c, material_sym *m, const mtl_layer *layer, param_env *env);

/* pattern_ir.c: scalar operations that fold constants, simplify identities
 * and share equal subexpressions; see the file's comment. */
sym sym_const(double k);
sym ir_input(mtl_compiler *c, int reg);
sym ir_op(mtl_compiler *c, mtl_opcode op, sym a, sym b, sym t);
sym ir_op1(mtl_compiler *c, mtl_opcode op, sym a);
sym ir_op2(mtl_compiler *c, mtl_opcode op, sym a, sym b);
uint32_t ir_texture(mtl_compiler *c, uint32_t texture, int first, int count, sym s, sym t,
                    double ks, double kt);
sym ir_channel(mtl_compiler *c, uint32_t tex, int k);
/* The program storing every slot of `slots` (MTL_PARAM_SLOTS of them) that is
 * a node, into out->program; 0, or -1 after a diagnostic. */
int ir_emit(mtl_compiler *c, const sym *slots, mtl_block *out);

/* lower.c */
/* Flatten surface s into *out and record its layers in c->layers (arena).
 * Returns 0, or -1 after diagnostics (c->layers then holds what was folded). */
int lower_surface(mtl_compiler *c, const mtl_surface_decl *s, mtl_block *out);

#endif /* MTL_COMPILER_INTERNAL_H */
