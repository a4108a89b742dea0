/*
 * hair_block.c - a hair block as mtl_hair_params (mtl/hair_block.h).
 */
#include "mtl/hair_block.h"

#include <string.h>

_Static_assert(MTL_HAIRCOLOR_FIBRE == (int)MTL_HAIR_COLOR_FIBRE &&
                   MTL_HAIRCOLOR_ABSORPTION == (int)MTL_HAIR_COLOR_ABSORPTION &&
                   MTL_HAIRCOLOR_MELANIN == (int)MTL_HAIR_COLOR_MELANIN &&
                   MTL_HAIRCOLOR_VOLUME == (int)MTL_HAIR_COLOR_VOLUME,
               "hairColorSource words follow mtl_hair_color_source");
_Static_assert(MTL_HAIRRESIDUAL_ZINKE == (int)MTL_HAIR_RESIDUAL_ZINKE &&
                   MTL_HAIRRESIDUAL_KAJIYA == (int)MTL_HAIR_RESIDUAL_KAJIYA,
               "hairResidualModel words follow mtl_hair_residual_model");

/* The index, or `fallback` when it is outside [0, count). */
static int enum_index(int32_t index, int count, int fallback)
{
    return index >= 0 && index < count ? (int)index : fallback;
}

/* Every hair field of p into *out. */
void mtl_hair_params_from(const mtl_params *p, mtl_hair_params *out)
{
    mtl_hair_params_default(out);
    out->color_source = (mtl_hair_color_source)enum_index(p->hairColorSource, 4,
                                                          MTL_HAIR_COLOR_FIBRE);
    out->color = p->hairColor;
    out->sigma_a = p->hairAbsorption;
    out->eumelanin = p->hairEumelanin;
    out->pheomelanin = p->hairPheomelanin;
    out->eta = p->hairIor;
    out->cuticle_tilt_deg = p->hairCuticleTilt;
    out->roughness_longitudinal = p->hairLongitudinalRoughness;
    out->roughness_azimuthal = p->hairAzimuthalRoughness;
    out->glint_gain = p->hairGlintGain;
    out->glint_width_deg = p->hairGlintWidth;
    out->residual_gain = p->hairResidualGain;
    out->residual_model = (mtl_hair_residual_model)enum_index(p->hairResidualModel, 2,
                                                              MTL_HAIR_RESIDUAL_ZINKE);
    out->energy_compensation = p->hairEnergyCompensation;
    out->gain_r = p->hairGainR;
    out->gain_tt = p->hairGainTT;
    out->gain_trt = p->hairGainTRT;
}

/* The constants of a hair block; an error for a surface block. */
int mtl_hair_params_from_block(const mtl_block *b, mtl_hair_params *out, mtl_error *err)
{
    if (!b || b->kind != MTL_BLOCK_HAIR) {
        mtl_hair_params_default(out);
        return mtl_error_set(err, "'%.63s' is not a hair block (its kind is %s)",
                             b ? b->surface : "(null)",
                             b && mtl_block_kind_name(b->kind) ? mtl_block_kind_name(b->kind)
                                                                : "unknown");
    }
    mtl_hair_params_from(&b->params, out);
    return 0;
}
