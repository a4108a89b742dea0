/*
 * test_hair_block.c - a hair block as mtl_hair_params (mtl/hair_block.h):
 * the schema's hair defaults are mtl_hair_params_default, every field maps
 * to its own parameter, the enums keep their orders, and a surface block is
 * refused.
 */
#include <string.h>

#include "harness.h"
#include "mtl/hair_block.h"

/* The defaults of the schema's hair rows are those of mtl_hair_params. */
static void test_defaults_agree(void)
{
    mtl_block b;
    mtl_block_init(&b);
    b.kind = MTL_BLOCK_HAIR;
    b.active_lobes = mtl_block_kind_active(b.kind, &b.params);
    mtl_hair_params got, want;
    mtl_error err = {""};
    CHECK_EQ_INT(mtl_hair_params_from_block(&b, &got, &err), 0);
    mtl_hair_params_default(&want);
    CHECK_EQ_INT(got.color_source, want.color_source);
    CHECK(got.color.r == want.color.r && got.color.g == want.color.g &&
          got.color.b == want.color.b);
    CHECK(got.sigma_a.r == want.sigma_a.r && got.sigma_a.b == want.sigma_a.b);
    CHECK(got.eumelanin == want.eumelanin && got.pheomelanin == want.pheomelanin);
    CHECK(got.eta == want.eta);
    CHECK(got.cuticle_tilt_deg == want.cuticle_tilt_deg);
    CHECK(got.roughness_longitudinal == want.roughness_longitudinal);
    CHECK(got.roughness_azimuthal == want.roughness_azimuthal);
    CHECK(got.glint_gain == want.glint_gain);
    CHECK(got.glint_width_deg == want.glint_width_deg);
    CHECK(got.residual_gain == want.residual_gain);
    CHECK_EQ_INT(got.residual_model, want.residual_model);
    CHECK(got.energy_compensation == want.energy_compensation);
    CHECK(got.gain_r == want.gain_r && got.gain_tt == want.gain_tt &&
          got.gain_trt == want.gain_trt);
    CHECK(memcmp(&got, &want, sizeof got) == 0); /* nothing else differs either */
}

/* Each parameter lands in its own field: set every one to a distinct value. */
static void test_fields(void)
{
    static const struct { const char *name, *value; } sets[] = {
        {"hairColorSource", "volume"}, {"hairColor", "0.1,0.2,0.3"},
        {"hairAbsorption", "4,5,6"},   {"hairEumelanin", "7"},
        {"hairPheomelanin", "8"},      {"hairIor", "1.7"},
        {"hairCuticleTilt", "-3"},     {"hairLongitudinalRoughness", "0.11"},
        {"hairAzimuthalRoughness", "0.12"}, {"hairGlintGain", "0.13"},
        {"hairGlintWidth", "14"},      {"hairResidualGain", "0.15"},
        {"hairResidualModel", "kajiya"}, {"hairEnergyCompensation", "0.16"},
        {"hairGainR", "0.17"},         {"hairGainTT", "0.18"},
        {"hairGainTRT", "0.19"},
    };
    mtl_block b;
    mtl_block_init(&b);
    b.kind = MTL_BLOCK_HAIR;
    b.active_lobes = mtl_block_kind_active(b.kind, &b.params);
    mtl_error err = {""};
    int hair_rows = 0;
    for (int i = 0; i < MTL_PARAM_COUNT; i++)
        hair_rows += mtl_param_get((mtl_param_id)i)->lobe == MTL_LOBE_HAIR;
    CHECK_EQ_INT(hair_rows, (int)(sizeof sets / sizeof sets[0]));
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        CHECK_MSG(mtl_block_set_param(&b, sets[i].name, sets[i].value, NULL, &err) == 0,
                  "%s: %s", sets[i].name, err.message);
    CHECK_MSG(mtl_block_validate(&b, &err) == 0, "%s", err.message);
    mtl_hair_params h;
    CHECK_EQ_INT(mtl_hair_params_from_block(&b, &h, &err), 0);
    CHECK_EQ_INT(h.color_source, MTL_HAIR_COLOR_VOLUME);
    CHECK(h.color.r == 0.1f && h.color.g == 0.2f && h.color.b == 0.3f);
    CHECK(h.sigma_a.r == 4 && h.sigma_a.g == 5 && h.sigma_a.b == 6);
    CHECK(h.eumelanin == 7 && h.pheomelanin == 8);
    CHECK(h.eta == 1.7f && h.cuticle_tilt_deg == -3);
    CHECK(h.roughness_longitudinal == 0.11f && h.roughness_azimuthal == 0.12f);
    CHECK(h.glint_gain == 0.13f && h.glint_width_deg == 14);
    CHECK(h.residual_gain == 0.15f && h.residual_model == MTL_HAIR_RESIDUAL_KAJIYA);
    CHECK(h.energy_compensation == 0.16f);
    CHECK(h.gain_r == 0.17f && h.gain_tt == 0.18f && h.gain_trt == 0.19f);
    /* Every word of each enum maps to the model's value of the same index. */
    static const char *const sources[] = {"fibre", "absorption", "melanin", "volume"};
    for (int k = 0; k < 4; k++) {
        CHECK_EQ_INT(mtl_block_set_param(&b, "hairColorSource", sources[k], NULL, &err), 0);
        mtl_hair_params_from(&b.params, &h);
        CHECK_EQ_INT(h.color_source, k);
    }
    /* An index outside the set (a block never has one) becomes the default. */
    mtl_params p = b.params;
    p.hairColorSource = 9;
    p.hairResidualModel = -1;
    mtl_hair_params_from(&p, &h);
    CHECK_EQ_INT(h.color_source, MTL_HAIR_COLOR_FIBRE);
    CHECK_EQ_INT(h.residual_model, MTL_HAIR_RESIDUAL_ZINKE);
}

static void test_surface_refused(void)
{
    mtl_block b;
    mtl_block_init(&b);
    snprintf(b.surface, sizeof b.surface, "Plastic");
    mtl_hair_params h;
    mtl_error err = {""};
    CHECK_EQ_INT(mtl_hair_params_from_block(&b, &h, &err), -1);
    CHECK_STR(err.message, "'Plastic' is not a hair block (its kind is surface)");
    mtl_hair_params want;
    mtl_hair_params_default(&want);
    CHECK(memcmp(&h, &want, sizeof h) == 0);
}

int main(void)
{
    test_defaults_agree();
    test_fields();
    test_surface_refused();
    return test_summary("test_hair_block");
}
