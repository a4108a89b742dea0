/*
 * tests/statistical/stat_cases.c - the test grid: every lobe alone over its own
 * relevant parameters (stratified, not the full cross product), and every
 * stdlib material as a whole. Blocks are made through the public API only:
 * mtl_block_init, then mtl_block_set_param to switch the default diffuse off
 * and set the lobe's parameters ("!name=value" writes the field directly,
 * bypassing the documented range, e.g. an inverted glass IOR).
 */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mtl/compiler.h"
#include "stat.h"

#ifndef MTL_SOURCE_DIR
#define MTL_SOURCE_DIR "."
#endif

/* Azimuth of every view direction: off the tangent axes, so that anisotropy
 * matters, and off the grid's cell edges. */
#define VIEW_PHI 0.7
/* Most stdlib materials a run handles. */
#define MATERIALS_MAX 64

static const double mu_values[MU_COUNT] = {1.0, 0.5, 0.05, 1e-4};

/* The lobes are white (colours and gains 1) so that the same grid serves the
 * furnace test; the chi-square and consistency tests do not care. */
#define WHITE_SPEC(P) P "FaceColor=1;" P "EdgeColor=1;"
#define GLASS_WHITE "reflectionGain=1;refractionGain=1;refractionColor=1;"
#define IRID_WHITE                                                                      \
    "iridescenceFaceGain=1;iridescenceEdgeGain=1;iridescencePrimaryColor=1;"            \
    "iridescenceSecondaryColor=1;"
#define PHYS(P, ior, k) P "FresnelMode=physical;" P "FaceColor=1;" P "Ior=" ior ";" \
                        P "ExtinctionCoeff=" k ";"
/* Slope moments of a footprint: mean slopes (0.3, -0.1), covariance
 * (0.06, 0.04, 0.01). */
#define B2R_MOMENTS(P) P "BumpSlopeX=0.3;" P "BumpSlopeY=-0.1;" P "BumpSlopeXX=0.15;" \
                       P "BumpSlopeYY=0.05;" P "BumpSlopeXY=-0.02"
typedef struct config {
    int lobe;
    const char *name;
    const char *params;
    unsigned mus, flags;
} config;

static const config configs[] = {
    /* diffuse: Lambert (r = 0) and EON; both must keep a white furnace at 1. */
    {MTL_LOBE_DIFFUSE, "diffuse lambert", "diffuseColor=1;diffuseRoughness=0", MU_ALL, CASE_ONE},
    {MTL_LOBE_DIFFUSE, "diffuse eon r=0.5", "diffuseColor=1;diffuseRoughness=0.5", MU_ALL, 0},
    {MTL_LOBE_DIFFUSE, "diffuse eon r=1", "diffuseColor=1;diffuseRoughness=1", MU_ALL, CASE_ONE},
    {MTL_LOBE_BACK_DIFFUSE, "backDiffuse", "diffuseBackGain=1;diffuseBackColor=1", MU_ALL,
     CASE_BELOW | CASE_ONE},
    /* primary specular: GGX and Beckmann, roughness, anisotropy, Fresnel modes. */
    {MTL_LOBE_SPECULAR, "specular r=0", WHITE_SPEC("specular") "specularRoughness=0", MU_ALL,
     CASE_DELTA | CASE_ART_F},
    {MTL_LOBE_SPECULAR, "specular r=1e-4", WHITE_SPEC("specular") "specularRoughness=0.0001",
     MU_MID, CASE_DELTA | CASE_ART_F},
    {MTL_LOBE_SPECULAR, "specular r=0 face=0.04",
     "specularFaceColor=0.04;specularEdgeColor=1;specularRoughness=0", MU_ALL,
     CASE_DELTA | CASE_ART_F},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.05", WHITE_SPEC("specular") "specularRoughness=0.05",
     MU_ALL, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.5", WHITE_SPEC("specular") "specularRoughness=0.5",
     MU_ALL, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=1", WHITE_SPEC("specular") "specularRoughness=1", MU_ALL,
     0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.5 aniso=+0.9",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularAnisotropy=0.9", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.5 aniso=-0.9",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularAnisotropy=-0.9", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.05 aniso=+0.9",
     WHITE_SPEC("specular") "specularRoughness=0.05;specularAnisotropy=0.9", MU_05, 0},
    {MTL_LOBE_SPECULAR, "specular beckmann r=0.05",
     WHITE_SPEC("specular") "specularRoughness=0.05;specularModelType=beckmann", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular beckmann r=0.5",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularModelType=beckmann", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular beckmann r=1",
     WHITE_SPEC("specular") "specularRoughness=1;specularModelType=beckmann", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular beckmann r=0.5 aniso=+0.9",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularAnisotropy=0.9;"
     "specularModelType=beckmann", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular beckmann r=0.5 aniso=-0.9",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularAnisotropy=-0.9;"
     "specularModelType=beckmann", MU_05, 0},
    {MTL_LOBE_SPECULAR, "specular physical ior=1.0001 k=0 r=0.5",
     PHYS("specular", "1.0001", "0") "specularRoughness=0.5", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular physical ior=1.33 k=0 r=0.5",
     PHYS("specular", "1.33", "0") "specularRoughness=0.5", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular physical ior=2.4 k=0 r=0.5",
     PHYS("specular", "2.4", "0") "specularRoughness=0.5", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular physical ior=1.5 k=5 r=0.5",
     PHYS("specular", "1.5", "5") "specularRoughness=0.5", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular physical ior=1.5 k=5 r=0.05",
     PHYS("specular", "1.5", "5") "specularRoughness=0.05", MU_05, 0},
    {MTL_LOBE_SPECULAR, "specular physical ior=2.4 k=0 r=0",
     PHYS("specular", "2.4", "0") "specularRoughness=0", MU_MID, CASE_DELTA},
    {MTL_LOBE_SPECULAR, "specular artistic face=0.04 r=0.3",
     "specularFaceColor=0.04;specularEdgeColor=1;specularRoughness=0.3", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.5 compensation=1",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularEnergyCompensation=1", MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=1 compensation=1",
     WHITE_SPEC("specular") "specularRoughness=1;specularEnergyCompensation=1", MU_MID, 0},
    /* rough specular: the same implementation, a lighter sweep. */
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular r=0",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=0", MU_05, CASE_DELTA | CASE_ART_F},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular r=0.05",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=0.05", MU_MID, 0},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular r=0.5",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=0.5", MU_ALL, 0},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular r=1",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=1", MU_MID, 0},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular r=0.5 aniso=-0.9",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=0.5;roughSpecularAnisotropy=-0.9",
     MU_MID, 0},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular beckmann r=0.5",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=0.5;roughSpecularModelType=beckmann",
     MU_05, 0},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular physical ior=1.5 k=5 r=0.5",
     PHYS("roughSpecular", "1.5", "5") "roughSpecularRoughness=0.5", MU_05, 0},
    /* clearcoat: smooth, rough, anisotropic, absorbing, physical. */
    {MTL_LOBE_CLEARCOAT, "clearcoat r=0", WHITE_SPEC("clearcoat") "clearcoatRoughness=0",
     MU_MID, CASE_DELTA | CASE_ART_F},
    {MTL_LOBE_CLEARCOAT, "clearcoat r=0.05", WHITE_SPEC("clearcoat") "clearcoatRoughness=0.05",
     MU_MID, 0},
    {MTL_LOBE_CLEARCOAT, "clearcoat r=0.5", WHITE_SPEC("clearcoat") "clearcoatRoughness=0.5",
     MU_ALL, 0},
    {MTL_LOBE_CLEARCOAT, "clearcoat r=0.5 aniso=+0.9",
     WHITE_SPEC("clearcoat") "clearcoatRoughness=0.5;clearcoatAnisotropy=0.9", MU_05, 0},
    {MTL_LOBE_CLEARCOAT, "clearcoat r=0.5 thickness=1 absorption=0.5",
     WHITE_SPEC("clearcoat") "clearcoatRoughness=0.5;clearcoatThickness=1;"
     "clearcoatAbsorptionTint=0.5", MU_MID, 0},
    {MTL_LOBE_CLEARCOAT, "clearcoat physical ior=1.5 k=0 r=0.3",
     PHYS("clearcoat", "1.5", "0") "clearcoatRoughness=0.3", MU_MID, 0},
    /* iridescence: artistic ramp and physical thin film (0 nm and thicker). */
    {MTL_LOBE_IRIDESCENCE, "iridescence artistic r=0.5", IRID_WHITE "iridescenceRoughness=0.5",
     MU_ALL, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence artistic r=0.05",
     IRID_WHITE "iridescenceRoughness=0.05", MU_MID, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence artistic r=0", IRID_WHITE "iridescenceRoughness=0",
     MU_MID, CASE_DELTA},
    {MTL_LOBE_IRIDESCENCE, "iridescence artistic default colours r=0.5",
     "iridescenceFaceGain=1;iridescenceEdgeGain=1;iridescenceRoughness=0.5", MU_05, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence physical film=0nm r=0.5",
     IRID_WHITE "iridescenceMode=physical;iridescenceThickness=0;iridescenceRoughness=0.5",
     MU_MID, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence physical film=0nm r=0.05",
     IRID_WHITE "iridescenceMode=physical;iridescenceThickness=0;iridescenceRoughness=0.05",
     MU_05, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence physical film=500nm r=0.5",
     IRID_WHITE "iridescenceMode=physical;iridescenceThickness=500;iridescenceRoughness=0.5",
     MU_MID, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence physical film=1200nm substrate=2.4 r=0.2",
     IRID_WHITE "iridescenceMode=physical;iridescenceThickness=1200;"
     "iridescenceSubstrateIor=2.4;iridescenceRoughness=0.2", MU_05, 0},
    {MTL_LOBE_IRIDESCENCE, "iridescence physical film=500nm r=0",
     IRID_WHITE "iridescenceMode=physical;iridescenceThickness=500;iridescenceRoughness=0",
     MU_05, CASE_DELTA},
    /* fuzz: cone angles across the documented range. */
    {MTL_LOBE_FUZZ, "fuzz cone=1", "fuzzGain=1;fuzzColor=1;fuzzConeAngle=1", MU_MID,
     CASE_NONRECIP},
    {MTL_LOBE_FUZZ, "fuzz cone=8", "fuzzGain=1;fuzzColor=1;fuzzConeAngle=8", MU_ALL,
     CASE_NONRECIP},
    {MTL_LOBE_FUZZ, "fuzz cone=45", "fuzzGain=1;fuzzColor=1;fuzzConeAngle=45", MU_ALL,
     CASE_NONRECIP},
    {MTL_LOBE_FUZZ, "fuzz cone=89", "fuzzGain=1;fuzzColor=1;fuzzConeAngle=89", MU_MID,
     CASE_NONRECIP},
    /* subsurface: every model, and the mean free path at its bounds. */
    {MTL_LOBE_SUBSURFACE, "subsurface jensen",
     "subsurfaceGain=1;subsurfaceColor=1;subsurfaceType=jensen", MU_MID, 0},
    {MTL_LOBE_SUBSURFACE, "subsurface deon", "subsurfaceGain=1;subsurfaceColor=1;subsurfaceType=deon",
     MU_MID, 0},
    {MTL_LOBE_SUBSURFACE, "subsurface burley",
     "subsurfaceGain=1;subsurfaceColor=1;subsurfaceType=burley", MU_MID, 0},
    {MTL_LOBE_SUBSURFACE, "subsurface pathTraced",
     "subsurfaceGain=1;subsurfaceColor=1;subsurfaceType=pathTraced", MU_MID, 0},
    {MTL_LOBE_SUBSURFACE, "subsurface burley dmfp=0",
     "subsurfaceGain=1;subsurfaceColor=1;subsurfaceDmfp=0", MU_05, 0},
    {MTL_LOBE_SUBSURFACE, "subsurface burley dmfp=10000",
     "subsurfaceGain=1;subsurfaceColor=1;subsurfaceDmfp=10000", MU_05, 0},
    {MTL_LOBE_SUBSURFACE, "subsurface pathTraced g=0.9",
     "subsurfaceGain=1;subsurfaceColor=1;subsurfaceType=pathTraced;"
     "subsurfaceDirectionality=0.9", MU_05, 0},
    /* single scatter: phase anisotropy, boundary IOR, mean free path. */
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter g=0", "singlescatterGain=1;singlescatterColor=1",
     MU_ALL, 0},
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter g=-0.9",
     "singlescatterGain=1;singlescatterColor=1;singlescatterDirectionality=-0.9", MU_MID, 0},
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter g=0.9",
     "singlescatterGain=1;singlescatterColor=1;singlescatterDirectionality=0.9", MU_MID, 0},
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter g=0.99",
     "singlescatterGain=1;singlescatterColor=1;singlescatterDirectionality=0.99", MU_05, 0},
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter ior=1",
     "singlescatterGain=1;singlescatterColor=1;singlescatterIor=1", MU_05, 0},
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter ior=2.4",
     "singlescatterGain=1;singlescatterColor=1;singlescatterIor=2.4", MU_05, 0},
    {MTL_LOBE_SINGLE_SCATTER, "singleScatter mfp=0",
     "singlescatterGain=1;singlescatterColor=1;singlescatterMfp=0", MU_05, 0},
    /* glass: smooth (delta) and rough, IORs near 1, common, high, inverted;
     * every view also from below the surface. */
    {MTL_LOBE_GLASS, "glass r=0 ior=1.5", GLASS_WHITE "glassRoughness=0;glassIor=1.5", MU_ALL,
     CASE_BELOW | CASE_DELTA | CASE_ONE | CASE_GLASS_F},
    {MTL_LOBE_GLASS, "glass r=1e-4 ior=1.5", GLASS_WHITE "glassRoughness=0.0001;glassIor=1.5",
     MU_MID, CASE_BELOW | CASE_DELTA | CASE_ONE | CASE_GLASS_F},
    {MTL_LOBE_GLASS, "glass r=0 ior=1.0001", GLASS_WHITE "glassRoughness=0;glassIor=1.0001",
     MU_05, CASE_BELOW | CASE_DELTA | CASE_ONE | CASE_GLASS_F},
    {MTL_LOBE_GLASS, "glass r=0 ior=1.33", GLASS_WHITE "glassRoughness=0;glassIor=1.33", MU_05,
     CASE_BELOW | CASE_DELTA | CASE_ONE | CASE_GLASS_F},
    {MTL_LOBE_GLASS, "glass r=0 ior=2.4", GLASS_WHITE "glassRoughness=0;glassIor=2.4", MU_MID,
     CASE_BELOW | CASE_DELTA | CASE_ONE | CASE_GLASS_F},
    {MTL_LOBE_GLASS, "glass r=0 ior=1/1.5", GLASS_WHITE "glassRoughness=0;!glassIor=0.6666667",
     MU_MID, CASE_BELOW | CASE_DELTA | CASE_ONE | CASE_GLASS_F},
    {MTL_LOBE_GLASS, "glass r=0.05 ior=1.5", GLASS_WHITE "glassRoughness=0.05;glassIor=1.5",
     MU_MID, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 ior=1.5", GLASS_WHITE "glassRoughness=0.5;glassIor=1.5", MU_ALL,
     CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=1 ior=1.5", GLASS_WHITE "glassRoughness=1;glassIor=1.5", MU_MID,
     CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 ior=1.0001", GLASS_WHITE "glassRoughness=0.5;glassIor=1.0001",
     MU_05, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 ior=1.33", GLASS_WHITE "glassRoughness=0.5;glassIor=1.33",
     MU_MID, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 ior=2.4", GLASS_WHITE "glassRoughness=0.5;glassIor=2.4", MU_MID,
     CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 ior=1/1.5",
     GLASS_WHITE "glassRoughness=0.5;!glassIor=0.6666667", MU_MID, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 aniso=+0.9",
     GLASS_WHITE "glassRoughness=0.5;glassAnisotropy=0.9;glassIor=1.5", MU_05, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 aniso=-0.9",
     GLASS_WHITE "glassRoughness=0.5;glassAnisotropy=-0.9;glassIor=1.5", MU_05, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 reflection only",
     "reflectionGain=1;refractionGain=0;glassRoughness=0.5;glassIor=1.5", MU_05, CASE_BELOW},
    {MTL_LOBE_GLASS, "glass r=0.5 refraction only",
     "reflectionGain=0;refractionGain=1;refractionColor=1;glassRoughness=0.5;glassIor=1.5",
     MU_05, CASE_BELOW},
    /* Bump-To-Roughness moments (b2r.h): a tilted mean normal (slopes 0.3 and
     * -0.1, about 17 degrees) and an anisotropic, correlated covariance; the
     * lobe works in its own frame and is zero below the shading surface.
     * Last in the list: the tests seed each case by its index, so cases added
     * at the end leave every other case's random stream as it was. */
    {MTL_LOBE_SPECULAR, "specular ggx r=0.3 b2r tilted",
     WHITE_SPEC("specular") "specularRoughness=0.3;" B2R_MOMENTS("specular"), MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular beckmann r=0.3 b2r tilted",
     WHITE_SPEC("specular") "specularRoughness=0.3;specularModelType=beckmann;"
     B2R_MOMENTS("specular"), MU_MID, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0 b2r covariance only",
     WHITE_SPEC("specular") "specularRoughness=0;specularBumpSlopeXX=0.02;"
     "specularBumpSlopeYY=0.005", MU_05, 0},
    {MTL_LOBE_SPECULAR, "specular ggx r=0.5 b2r compensation=1",
     WHITE_SPEC("specular") "specularRoughness=0.5;specularEnergyCompensation=1;"
     B2R_MOMENTS("specular"), MU_05, 0},
    {MTL_LOBE_ROUGH_SPECULAR, "roughSpecular r=0.5 b2r tilted",
     WHITE_SPEC("roughSpecular") "roughSpecularRoughness=0.5;" B2R_MOMENTS("roughSpecular"),
     MU_05, 0},
    {MTL_LOBE_CLEARCOAT, "clearcoat r=0.05 b2r tilted",
     WHITE_SPEC("clearcoat") "clearcoatRoughness=0.05;" B2R_MOMENTS("clearcoat"), MU_MID, 0},
};

/* ---- blocks from parameter strings ---- */

/* "!name=v" or "!name=r,g,b": store the numbers directly (no validation). */
static int set_direct(mtl_block *b, const char *name, size_t len, const char *value)
{
    int id = mtl_param_find(name, (uint32_t)len);
    float v[3] = {0, 0, 0};
    int n = sscanf(value, "%f,%f,%f", &v[0], &v[1], &v[2]);
    if (id < 0 || n < 1) return -1;
    if (n == 1) v[1] = v[2] = v[0];
    mtl_params_set(&b->params, (mtl_param_id)id, v);
    b->active_lobes = mtl_block_compute_active(&b->params);
    return 0;
}

/* One "name=value" item through mtl_block_set_param; a clamped value is an
 * error of the grid (only "!" items may leave the documented range). */
static int set_item(mtl_block *b, const char *item, const char *case_name)
{
    const char *eq = strchr(item, '=');
    if (!eq) return -1;
    char name[64];
    int direct = item[0] == '!';
    size_t len = (size_t)(eq - item) - (size_t)direct;
    if (len >= sizeof name) return -1;
    memcpy(name, item + direct, len);
    name[len] = '\0';
    if (direct) return set_direct(b, name, len, eq + 1);
    int clamped = 0;
    mtl_error err;
    if (mtl_block_set_param(b, name, eq + 1, &clamped, &err) != 0 || clamped) {
        fprintf(stderr, "case '%s': cannot set %s: %s\n", case_name, item,
                clamped ? "clamped to the documented range" : err.message);
        return -1;
    }
    return 0;
}

/* The block of one lobe alone: defaults, the default diffuse off (unless the
 * lobe is the diffuse), then the items of `params` separated by ';'. */
static int make_lobe_block(mtl_block *b, int lobe, const char *params, const char *case_name)
{
    mtl_block_init(b);
    if (lobe != MTL_LOBE_DIFFUSE && set_item(b, "diffuseGain=0", case_name) != 0) return -1;
    char buf[512];
    snprintf(buf, sizeof buf, "%s", params);
    for (char *save = NULL, *item = strtok_r(buf, ";", &save); item;
         item = strtok_r(NULL, ";", &save))
        if (set_item(b, item, case_name) != 0) return -1;
    if (b->active_lobes != (1u << (unsigned)lobe)) {
        fprintf(stderr, "case '%s': active lobes 0x%x, expected only lobe %d\n", case_name,
                b->active_lobes, lobe);
        return -1;
    }
    return 0;
}

/* ---- stdlib materials ---- */

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Sorted *.mtl names in dir; returns count or -1. names[i] are malloc'ed. */
static int list_materials(const char *dir, char *names[MATERIALS_MAX])
{
    DIR *d = opendir(dir);
    if (!d) {
        fprintf(stderr, "cannot open %s\n", dir);
        return -1;
    }
    int n = 0;
    for (struct dirent *e = readdir(d); e && n < MATERIALS_MAX; e = readdir(d)) {
        size_t len = strlen(e->d_name);
        if (len > 4 && strcmp(e->d_name + len - 4, ".mtl") == 0) names[n++] = strdup(e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], by_name);
    return n;
}

/* Fill a material case from a compiled block. */
static void material_case(stat_case *c, const char *label, const mtl_block *b)
{
    memset(c, 0, sizeof *c);
    snprintf(c->name, sizeof c->name, "material %s", label);
    c->lobe = -1;
    c->mus = MU_1 | MU_05 | MU_005;
    c->flags = CASE_MATERIAL;
    if (b->active_lobes & (1u << MTL_LOBE_GLASS)) c->flags |= CASE_BELOW;
    /* The dispatcher's only layering, the clearcoat's Beer-Lambert absorption
     * of the lobes below, is symmetric: only fuzz breaks reciprocity. */
    if (b->active_lobes & (1u << MTL_LOBE_FUZZ)) c->flags |= CASE_NONRECIP;
    c->block = *b;
}

/* Variants through mtl_block_set_param: rough versions of delta-only
 * materials (so that the chi-square sees them), a brushed metal, and
 * mixtures with the Kulla-Conty compensation on (so that the tabulated runs
 * judge its lobe on the direction table's grid). settings: "name=value"
 * pairs separated by ';'. */
static int material_variants(stat_case *cases, int n, const char *file, const mtl_block *b)
{
    static const struct { const char *file, *settings, *label; } v[] = {
        {"Glass.mtl", "glassRoughness=0.3", "Glass glassRoughness=0.3"},
        {"SoapFilm.mtl", "iridescenceRoughness=0.3", "SoapFilm iridescenceRoughness=0.3"},
        {"Metal.mtl", "specularAnisotropy=0.9", "Metal specularAnisotropy=0.9"},
        {"CarPaint.mtl", "specularEnergyCompensation=1", "CarPaint specularEnergyCompensation=1"},
        {"CarPaint.mtl", "specularEnergyCompensation=1;clearcoatRoughness=0.4",
         "CarPaint specularEnergyCompensation=1 clearcoatRoughness=0.4"},
        {"Plastic.mtl",
         "specularEnergyCompensation=1;specularRoughness=1;specularFaceColor=1;diffuseGain=0.2",
         "Plastic white specular r=1 specularEnergyCompensation=1 diffuseGain=0.2"},
        {"Rubber.mtl", "specularEnergyCompensation=1;roughSpecularModelType=beckmann",
         "Rubber specularEnergyCompensation=1 roughSpecularModelType=beckmann"},
    };
    int added = 0;
    for (size_t i = 0; i < sizeof v / sizeof v[0]; i++) {
        if (strcmp(v[i].file, file) != 0) continue;
        mtl_block var = *b;
        char buf[256];
        snprintf(buf, sizeof buf, "%s", v[i].settings);
        for (char *save = NULL, *kv = strtok_r(buf, ";", &save); kv;
             kv = strtok_r(NULL, ";", &save)) {
            char *eq = strchr(kv, '=');
            mtl_error err;
            if (!eq) {
                fprintf(stderr, "%s: no '=' in \"%s\"\n", v[i].label, kv);
                return -1;
            }
            *eq = 0;
            if (mtl_block_set_param(&var, kv, eq + 1, NULL, &err) != 0) {
                fprintf(stderr, "%s: %s\n", v[i].label, err.message);
                return -1;
            }
        }
        material_case(&cases[n + added++], v[i].label, &var);
    }
    return added;
}

/* Compile every stdlib surface material into cases[n..]; returns the new count. */
static int add_materials(stat_case *cases, int n)
{
    const char *dir = MTL_SOURCE_DIR "/stdlib_materials";
    char *names[MATERIALS_MAX];
    int count = list_materials(dir, names);
    mtl_compile_options opt;
    memset(&opt, 0, sizeof opt);
    opt.stdlib_dir = dir;
    mtl_compiler *cc = count > 0 ? mtl_compiler_create(&opt) : NULL;
    for (int i = 0; i < count && n >= 0; i++) {
        char path[1024], label[96];
        mtl_block b;
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        mtl_compiler_reset(cc);
        if (mtl_compiler_compile(cc, path, NULL, &b) != 0) {
            mtl_diags_print(mtl_compiler_diags(cc), mtl_compiler_sources(cc), stderr);
            n = -1;
            break;
        }
        /* Hair materials are not BSDFs: the hair suite (tests/hair) checks them. */
        if (b.kind == MTL_BLOCK_HAIR) continue;
        snprintf(label, sizeof label, "%.*s", (int)(strlen(names[i]) - 4), names[i]);
        material_case(&cases[n++], label, &b);
        int added = material_variants(cases, n, names[i], &b);
        n = added < 0 ? -1 : n + added;
    }
    for (int i = 0; i < count; i++) free(names[i]);
    mtl_compiler_destroy(&cc);
    return count < 0 ? -1 : n;
}

/* Every lobe config of the table, then the stdlib materials (stat.h). */
int stat_cases_build(stat_case **out)
{
    int nconf = (int)(sizeof configs / sizeof configs[0]);
    stat_case *cases = calloc((size_t)(nconf + 4 * MATERIALS_MAX), sizeof *cases);
    if (!cases) return -1;
    for (int i = 0; i < nconf; i++) {
        stat_case *c = &cases[i];
        snprintf(c->name, sizeof c->name, "%s", configs[i].name);
        c->lobe = configs[i].lobe;
        c->mus = configs[i].mus;
        c->flags = configs[i].flags;
        if (make_lobe_block(&c->block, c->lobe, configs[i].params, c->name) != 0) {
            free(cases);
            return -1;
        }
    }
    int n = add_materials(cases, nconf);
    if (n < 0) {
        free(cases);
        return -1;
    }
    *out = cases;
    return n;
}

/* Each case times its viewing cosines, from below too for CASE_BELOW. */
int stat_units_build(const stat_case *cases, int ncases, stat_unit **out)
{
    stat_unit *u = calloc((size_t)ncases * 2 * MU_COUNT, sizeof *u);
    int n = 0;
    for (int i = 0; u && i < ncases; i++) {
        for (int m = 0; m < MU_COUNT; m++) {
            if (!(cases[i].mus & (1u << m))) continue;
            mtl_vec3 w = stat_dir(mu_values[m], VIEW_PHI);
            u[n++] = (stat_unit){&cases[i], w, mu_values[m]};
            if (cases[i].flags & CASE_BELOW) {
                mtl_vec3 below = {w.x, w.y, -w.z};
                u[n++] = (stat_unit){&cases[i], below, -mu_values[m]};
            }
        }
    }
    *out = u;
    return u ? n : -1;
}

/* ---- BSDF helpers ---- */

/* Normal +z, tangent +x: world and local frame coincide. */
mtl_shading_point stat_shading_point(void)
{
    mtl_shading_point sp;
    memset(&sp, 0, sizeof sp);
    sp.normal.z = 1.0f;
    sp.tangent.x = 1.0f;
    return sp;
}

/* MTL_STAT_TABULATE set (and not "0"): every BSDF is set up with its
 * direction table (mtl_bsdf_options.tabulate), so that the tests judge the
 * tabulated mixture. */
int stat_tabulate(void)
{
    const char *t = getenv("MTL_STAT_TABULATE");
    return t && *t && strcmp(t, "0") != 0;
}

/* mtl_bsdf_setup with the default selection; returns its lobe count. */
int stat_bsdf_setup(mtl_bsdf *b, const stat_case *c, int no_mis, mtl_transport mode)
{
    mtl_shading_point sp = stat_shading_point();
    mtl_bsdf_options opt;
    memset(&opt, 0, sizeof opt);
    opt.no_mis = no_mis;
    opt.mode = mode;
    opt.tabulate = stat_tabulate();
    return mtl_bsdf_setup(b, &c->block, &sp, &opt);
}

/* glassIor as stored (possibly outside its range), 0 without glass. */
double stat_case_glass_ior(const stat_case *c)
{
    if (!(c->block.active_lobes & (1u << MTL_LOBE_GLASS))) return 0;
    return c->block.params.glassIor;
}

/* Mirror, straight through and (with glass) the Snell direction of w. */
int stat_case_seeds(const stat_case *c, mtl_vec3 w, mtl_vec3 seeds[8])
{
    int n = 0;
    seeds[n++] = stat_mirror(w);
    seeds[n++] = (mtl_vec3){-w.x, -w.y, -w.z};
    double ior = stat_case_glass_ior(c);
    mtl_vec3 t;
    if (ior > 0 && stat_refract(w, ior, &t)) seeds[n++] = t;
    return n;
}
