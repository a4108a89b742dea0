/*
 * compiler/src/limits.c - the counts a compile accepts (mtl/compiler.h,
 * MTL_COMPILE_MAX_*): parameters and enum words of a material, layers of a
 * surface, overrides of a layer. The checks that follow them (duplicates,
 * override matching) are quadratic in these counts, so the limits keep every
 * compile fast; the error points at the first item past the limit.
 */
#include "internal.h"

/* Parameters, and the words of each enum parameter. */
int limits_check_material(mtl_compiler *c, const mtl_material_decl *m)
{
    if (m->param_count > MTL_COMPILE_MAX_PARAMS) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, m->params[MTL_COMPILE_MAX_PARAMS].name.span,
                        "material '%s' has %u parameters; the limit is %d", m->name.text,
                        m->param_count, MTL_COMPILE_MAX_PARAMS);
        return -1;
    }
    for (uint32_t i = 0; i < m->param_count; i++) {
        const mtl_param_decl *p = &m->params[i];
        if (p->enum_word_count > MTL_COMPILE_MAX_ENUM_WORDS) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR,
                            p->enum_words[MTL_COMPILE_MAX_ENUM_WORDS].span,
                            "enum parameter '%s' has %u words; the limit is %d", p->name.text,
                            p->enum_word_count, MTL_COMPILE_MAX_ENUM_WORDS);
            return -1;
        }
    }
    return 0;
}

/* Layers, and the overrides of each layer. */
int limits_check_surface(mtl_compiler *c, const mtl_surface_decl *s)
{
    if (s->layer_count > MTL_COMPILE_MAX_LAYERS) {
        mtl_diag_report(&c->diags, MTL_SEV_ERROR, s->layers[MTL_COMPILE_MAX_LAYERS].span,
                        "surface '%s' has %u layers; the limit is %d", s->name.text,
                        s->layer_count, MTL_COMPILE_MAX_LAYERS);
        return -1;
    }
    for (uint32_t i = 0; i < s->layer_count; i++) {
        const mtl_layer *l = &s->layers[i];
        if (l->override_count > MTL_COMPILE_MAX_OVERRIDES) {
            mtl_diag_report(&c->diags, MTL_SEV_ERROR,
                            l->overrides[MTL_COMPILE_MAX_OVERRIDES].name.span,
                            "layer '%s' has %u overrides; the limit is %d", l->material.text,
                            l->override_count, MTL_COMPILE_MAX_OVERRIDES);
            return -1;
        }
    }
    return 0;
}
