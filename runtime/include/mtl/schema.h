/*
 * mtl/schema.h - the PxrSurface parameter schema: the one contract between the
 * compiler and the runtime.
 *
 * Every parameter a block carries is one row of MTL_PARAM_LIST below. The rows
 * drive the parser's checks, the lowering, the block layout (struct mtl_params),
 * the file format, the JSON names and the generated documentation; nothing is
 * listed twice by hand. Thread safety: everything here is constant data.
 */
#ifndef MTL_SCHEMA_H
#define MTL_SCHEMA_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The ten PxrSurface lobes, the surface-wide pseudo-lobe "global", and "hair",
 * the one lobe of a hair block (the PxrMarschnerHair-class fibre model of
 * mtl/hair.h; its parameters are a group of their own, never mixed with the
 * ten surface lobes in one block). X(ENUM_SUFFIX, name): `name` is the lobe's
 * block name in .mtl text and its key in the JSON form. The order is the bit
 * order of mtl_block.active_lobes; hair comes after global so that the ten
 * surface lobes keep bits 0..9 and MTL_LOBE_REAL_COUNT. */
#define MTL_LOBE_LIST(X)              \
    X(DIFFUSE, diffuse)               \
    X(BACK_DIFFUSE, backDiffuse)      \
    X(SPECULAR, specular)             \
    X(ROUGH_SPECULAR, roughSpecular)  \
    X(CLEARCOAT, clearcoat)           \
    X(IRIDESCENCE, iridescence)       \
    X(FUZZ, fuzz)                     \
    X(SUBSURFACE, subsurface)         \
    X(SINGLE_SCATTER, singleScatter)  \
    X(GLASS, glass)                   \
    X(GLOBAL, global)                 \
    X(HAIR, hair)

typedef enum mtl_lobe {
#define MTL_X_(e, n) MTL_LOBE_##e,
    MTL_LOBE_LIST(MTL_X_)
#undef MTL_X_
    MTL_LOBE_COUNT
} mtl_lobe;

/* Number of real surface lobes (everything before MTL_LOBE_GLOBAL). */
#define MTL_LOBE_REAL_COUNT ((int)MTL_LOBE_GLOBAL)

/* Value types of parameters. */
typedef enum mtl_type {
    MTL_TYPE_FLOAT, /* one 32-bit float */
    MTL_TYPE_COLOR, /* three 32-bit floats, scene-linear working space (lin_rec709) */
    MTL_TYPE_ENUM   /* one int32 index into the parameter's enum word set */
} mtl_type;

/* How two layers' values of a parameter combine under "over" (lang/SPEC.md).
 * With a = mask * lobe presence of the upper layer, A the coverage the lobe had
 * below, A' = a + (1 - a) A, and w = a / A':
 *   WEIGHT: premultiplied linear, v' = a v_up + (1 - a) v_below; a lobe no layer
 *           covered has weight 0. Gains and Fresnel colours, which scale a lobe.
 *   LINEAR: v' = lerp(v_below, v_up, w). Also every IOR n: linear n matched a
 *           closure mix better than blending F0 (tools/study chart 3).
 *   ALPHA:  a microfacet roughness r; blends the width alpha = r^2 linearly with
 *           w, r' = sqrt(lerp(r_below^2, r_up^2, w)): the smallest directional-
 *           albedo error against a closure mix (chart 3; lang/SPEC.md sec. 10).
 *   LOG:    a length; blends log(max(v, 1e-6)) with w.
 *   NONE:   surface-wide choice, never blended (two layers that set it differently
 *           are an error).
 * The numeric values are not stored anywhere (block files, JSON); the schema
 * hash covers every row's domain by name, so changing a row's domain changes it. */
typedef enum mtl_blend {
    MTL_BLEND_WEIGHT,
    MTL_BLEND_LINEAR,
    MTL_BLEND_ALPHA,
    MTL_BLEND_LOG,
    MTL_BLEND_NONE
} mtl_blend;

/* Hard validity of a value; outside it the value is impossible (an error), while
 * outside the documented range [lo, hi] it is only unusual (warning, clamped). */
typedef enum mtl_hard {
    MTL_HARD_NONE,     /* any finite value */
    MTL_HARD_NONNEG,   /* >= 0 */
    MTL_HARD_POSITIVE  /* > 0 */
} mtl_hard;

/* Enum word sets. X(ENUM_SUFFIX, "word0 word1 ...") */
#define MTL_ENUMSET_LIST(X)                          \
    X(NONE, "")                                      \
    X(FRESNEL, "artistic physical")                  \
    X(NDF, "beckmann ggx")                           \
    X(SUBSURFACE, "jensen deon burley pathTraced")   \
    X(IRIDESCENCE, "artistic physical")              \
    X(HAIR_COLOR, "fibre absorption melanin volume") \
    X(HAIR_RESIDUAL, "zinke kajiya")

typedef enum mtl_enumset {
#define MTL_X_(e, w) MTL_ENUMSET_##e,
    MTL_ENUMSET_LIST(MTL_X_)
#undef MTL_X_
    MTL_ENUMSET_COUNT
} mtl_enumset;

/* Enum values, named for use in runtime code. */
enum { MTL_FRESNEL_ARTISTIC = 0, MTL_FRESNEL_PHYSICAL = 1 };
enum { MTL_NDF_BECKMANN = 0, MTL_NDF_GGX = 1 };
enum { MTL_SSS_JENSEN = 0, MTL_SSS_DEON = 1, MTL_SSS_BURLEY = 2, MTL_SSS_PATH_TRACED = 3 };
enum { MTL_IRIDESCENCE_ARTISTIC = 0, MTL_IRIDESCENCE_PHYSICAL = 1 };
/* hairColorSource and hairResidualModel: the orders of mtl_hair_color_source
 * and mtl_hair_residual_model in mtl/hair.h (runtime/src/hair_block.c checks). */
enum { MTL_HAIRCOLOR_FIBRE = 0, MTL_HAIRCOLOR_ABSORPTION = 1, MTL_HAIRCOLOR_MELANIN = 2,
       MTL_HAIRCOLOR_VOLUME = 3 };
enum { MTL_HAIRRESIDUAL_ZINKE = 0, MTL_HAIRRESIDUAL_KAJIYA = 1 };

/* The specular families share their rows; P is the PxrSurface prefix. */
#define MTL_SPECULAR_ROWS(X, P, L, rough)                                                  \
    X(P##FresnelMode, ENUM, L, NONE, 0, 0, 0, 0, 1, NONE, FRESNEL,                        \
      "Fresnel mode: artistic (face/edge colours and shape) or physical (complex IOR).")    \
    X(P##FaceColor, COLOR, L, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,                           \
      "Artistic: reflectance at normal incidence. Physical: tint that scales the "         \
      "Fresnel reflectance. Zero in both colours turns the lobe off.")                     \
    X(P##EdgeColor, COLOR, L, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,                           \
      "Artistic: reflectance at grazing incidence. Unused in physical mode.")              \
    X(P##FresnelShape, FLOAT, L, LINEAR, 5, 0, 0, 0, 20, NONNEG, NONE,                       \
      "Artistic: exponent p of F = face + (edge - face)(1 - mu)^p.")                       \
    X(P##Ior, COLOR, L, LINEAR, 1.5f, 1.5f, 1.5f, 0.01f, 5, POSITIVE, NONE,                  \
      "Physical: real part n of the index of refraction per channel.")                     \
    X(P##ExtinctionCoeff, COLOR, L, LINEAR, 0, 0, 0, 0, 10, NONNEG, NONE,                    \
      "Physical: imaginary part k of the index of refraction per channel (0: dielectric).")\
    X(P##Roughness, FLOAT, L, ALPHA, rough, 0, 0, 0, 1, NONE, NONE,                          \
      "Perceptual roughness r; the microfacet width is alpha = r^2.")                      \
    X(P##Anisotropy, FLOAT, L, LINEAR, 0, 0, 0, -1, 1, NONE, NONE,                           \
      "Anisotropy in [-1, 1]; positive stretches highlights along the tangent.")           \
    X(P##ModelType, ENUM, L, NONE, 1, 0, 0, 0, 1, NONE, NDF,                                 \
      "Microfacet distribution: beckmann or ggx.")                                         \
    MTL_BUMP_ROWS(X, P, L)

/* Bump-To-Roughness (lang/SPEC.md sec. 16.7, docs/textures.md): the five
 * slope moments of a normal map's detail over the shading footprint, with
 * slopes (x, y) = (-nx / nz, -ny / nz) in the shading frame (x along the
 * tangent, y along normal x tangent). All zero (the default) is a flat
 * surface: the lobe is set up exactly as without them. They are set in .mtl
 * text only through P##BumpToRoughness = b2r("map.tx", ...), which reads them
 * from a 5-channel slope-moment map (`mtl b2r`); LINEAR blending of moments
 * is the exact area mix of two layers' slope distributions. */
#define MTL_BUMP_ROWS(X, P, L)                                                             \
    X(P##BumpSlopeX, FLOAT, L, LINEAR, 0, 0, 0, -10, 10, NONE, NONE,                         \
      "Bump-To-Roughness: mean slope E[x] along the tangent (0: flat).")                   \
    X(P##BumpSlopeY, FLOAT, L, LINEAR, 0, 0, 0, -10, 10, NONE, NONE,                         \
      "Bump-To-Roughness: mean slope E[y] across the tangent (0: flat).")                  \
    X(P##BumpSlopeXX, FLOAT, L, LINEAR, 0, 0, 0, 0, 100, NONNEG, NONE,                       \
      "Bump-To-Roughness: second moment E[x^2] of the slopes (0: flat).")                  \
    X(P##BumpSlopeYY, FLOAT, L, LINEAR, 0, 0, 0, 0, 100, NONNEG, NONE,                       \
      "Bump-To-Roughness: second moment E[y^2] of the slopes (0: flat).")                  \
    X(P##BumpSlopeXY, FLOAT, L, LINEAR, 0, 0, 0, -100, 100, NONE, NONE,                      \
      "Bump-To-Roughness: mixed moment E[x y] of the slopes (0: flat).")

/*
 * The parameter table.
 * X(name, TYPE, LOBE, BLEND, d0, d1, d2, lo, hi, HARD, ENUMSET, doc)
 *   name     PxrSurface's camelCase name; also the C field, JSON key and .mtl name
 *   TYPE     FLOAT, COLOR or ENUM (mtl_type)
 *   LOBE     the lobe the parameter belongs to (mtl_lobe suffix)
 *   BLEND    blend domain under "over" (mtl_blend suffix)
 *   d0..d2   default (a float uses d0, an enum the index d0, a colour all three)
 *   lo, hi   documented range: outside it the compiler warns and clamps
 *   HARD     impossible values (mtl_hard suffix): the compiler and reader refuse them
 *   ENUMSET  the enum's word set, NONE for numbers
 *   doc      meaning and units
 */
#define MTL_PARAM_LIST(X)                                                                  \
    X(diffuseGain, FLOAT, DIFFUSE, WEIGHT, 1, 0, 0, 0, 1, NONNEG, NONE,                      \
      "Scale of the diffuse lobe.")                                                        \
    X(diffuseColor, COLOR, DIFFUSE, LINEAR, 0.18f, 0.18f, 0.18f, 0, 1, NONNEG, NONE,         \
      "Diffuse albedo.")                                                                   \
    X(diffuseRoughness, FLOAT, DIFFUSE, LINEAR, 0, 0, 0, 0, 1, NONE, NONE,                   \
      "Oren-Nayar roughness: 0 is Lambert, continuous above.")                             \
    X(diffuseBackGain, FLOAT, BACK_DIFFUSE, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,             \
      "Scale of the back diffuse (lampshade) transmission lobe.")                          \
    X(diffuseBackColor, COLOR, BACK_DIFFUSE, LINEAR, 0.18f, 0.18f, 0.18f, 0, 1, NONNEG, NONE,\
      "Albedo of the back diffuse transmission.")                                          \
    MTL_SPECULAR_ROWS(X, specular, SPECULAR, 0.2f)                                         \
    MTL_SPECULAR_ROWS(X, roughSpecular, ROUGH_SPECULAR, 0.6f)                              \
    MTL_SPECULAR_ROWS(X, clearcoat, CLEARCOAT, 0)                                          \
    X(clearcoatThickness, FLOAT, CLEARCOAT, LINEAR, 0, 0, 0, 0, 10, NONNEG, NONE,            \
      "Coat thickness for absorption, in scene units (0: no absorption).")                \
    X(clearcoatAbsorptionTint, COLOR, CLEARCOAT, LINEAR, 0, 0, 0, 0, 1, NONNEG, NONE,        \
      "Absorption coefficient per unit thickness of the coat.")                           \
    X(iridescenceFaceGain, FLOAT, IRIDESCENCE, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,          \
      "Iridescence strength at normal incidence.")                                         \
    X(iridescenceEdgeGain, FLOAT, IRIDESCENCE, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,          \
      "Iridescence strength at grazing incidence.")                                        \
    X(iridescenceFresnelShape, FLOAT, IRIDESCENCE, LINEAR, 5, 0, 0, 0, 20, NONNEG, NONE,     \
      "Exponent of the face-to-edge gain blend.")                                          \
    X(iridescenceMode, ENUM, IRIDESCENCE, NONE, 0, 0, 0, 0, 1, NONE, IRIDESCENCE,            \
      "artistic (primary/secondary colour ramp) or physical (thin-film interference).")   \
    X(iridescencePrimaryColor, COLOR, IRIDESCENCE, LINEAR, 1, 0, 0, 0, 1, NONNEG, NONE,      \
      "Artistic: colour at normal incidence.")                                             \
    X(iridescenceSecondaryColor, COLOR, IRIDESCENCE, LINEAR, 0, 0, 1, 0, 1, NONNEG, NONE,    \
      "Artistic: colour at grazing incidence.")                                            \
    X(iridescenceCurve, FLOAT, IRIDESCENCE, LINEAR, 1, 0, 0, 0, 10, NONNEG, NONE,            \
      "Artistic: exponent of the primary-to-secondary ramp.")                              \
    X(iridescenceScale, FLOAT, IRIDESCENCE, LINEAR, 1, 0, 0, 0, 10, NONNEG, NONE,            \
      "Artistic: number of ramp repeats from face to edge.")                               \
    X(iridescenceThickness, FLOAT, IRIDESCENCE, LINEAR, 500, 0, 0, 0, 3000, NONNEG, NONE,    \
      "Physical: film thickness in nanometres.")                                           \
    X(iridescenceFilmIor, FLOAT, IRIDESCENCE, LINEAR, 1.33f, 0, 0, 1, 3, POSITIVE, NONE,     \
      "Physical: index of refraction of the film.")                                        \
    X(iridescenceSubstrateIor, FLOAT, IRIDESCENCE, LINEAR, 1.5f, 0, 0, 1, 5, POSITIVE, NONE, \
      "Physical: index of refraction beneath the film.")                                   \
    X(iridescenceRoughness, FLOAT, IRIDESCENCE, ALPHA, 0.2f, 0, 0, 0, 1, NONE, NONE,         \
      "Roughness of the iridescent lobe (alpha = r^2).")                                   \
    X(fuzzGain, FLOAT, FUZZ, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,                            \
      "Scale of the fuzz (fibre sheen) lobe.")                                             \
    X(fuzzColor, COLOR, FUZZ, LINEAR, 1, 1, 1, 0, 1, NONNEG, NONE,                           \
      "Colour of the fuzz.")                                                               \
    X(fuzzConeAngle, FLOAT, FUZZ, LINEAR, 8, 0, 0, 1, 89, POSITIVE, NONE,                    \
      "Longitudinal width of the fibre highlight, in degrees.")                            \
    X(subsurfaceType, ENUM, SUBSURFACE, NONE, 2, 0, 0, 0, 3, NONE, SUBSURFACE,               \
      "Subsurface model: jensen, deon, burley or pathTraced.")                             \
    X(subsurfaceGain, FLOAT, SUBSURFACE, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,                \
      "Scale of the subsurface lobe.")                                                     \
    X(subsurfaceColor, COLOR, SUBSURFACE, LINEAR, 0.83f, 0.79f, 0.75f, 0, 1, NONNEG, NONE,   \
      "Multiple-scattering albedo the subsurface model is inverted for.")                 \
    X(subsurfaceDmfp, FLOAT, SUBSURFACE, LOG, 10, 0, 0, 0, 10000, NONNEG, NONE,              \
      "Diffuse mean free path, in scene units.")                                           \
    X(subsurfaceDmfpColor, COLOR, SUBSURFACE, LINEAR, 0.851f, 0.557f, 0.395f, 0, 1, NONNEG,   \
      NONE, "Per-channel scale of subsurfaceDmfp.")                                        \
    X(subsurfaceDirectionality, FLOAT, SUBSURFACE, LINEAR, 0, 0, 0, -0.99f, 0.99f, NONE, NONE,\
      "Phase function anisotropy g (path-traced model).")                                  \
    X(subsurfaceBleed, FLOAT, SUBSURFACE, LINEAR, 0, 0, 0, 0, 1, NONNEG, NONE,               \
      "Non-exponential free-flight profile; 0 is exponential.")                            \
    X(subsurfaceIor, FLOAT, SUBSURFACE, LINEAR, 1.4f, 0, 0, 1, 3, POSITIVE, NONE,            \
      "Index of refraction of the scattering medium.")                                     \
    X(singlescatterGain, FLOAT, SINGLE_SCATTER, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,         \
      "Scale of the single-scattering lobe.")                                              \
    X(singlescatterColor, COLOR, SINGLE_SCATTER, LINEAR, 0.83f, 0.79f, 0.75f, 0, 1, NONNEG,  \
      NONE, "Single-scattering albedo of the medium.")                                     \
    X(singlescatterMfp, FLOAT, SINGLE_SCATTER, LOG, 10, 0, 0, 0, 10000, NONNEG, NONE,        \
      "Mean free path, in scene units.")                                                   \
    X(singlescatterMfpColor, COLOR, SINGLE_SCATTER, LINEAR, 1, 1, 1, 0, 1, NONNEG, NONE,     \
      "Per-channel scale of singlescatterMfp.")                                            \
    X(singlescatterDirectionality, FLOAT, SINGLE_SCATTER, LINEAR, 0, 0, 0, -0.99f, 0.99f,    \
      NONE, NONE, "Henyey-Greenstein anisotropy g of the medium.")                         \
    X(singlescatterIor, FLOAT, SINGLE_SCATTER, LINEAR, 1.3f, 0, 0, 1, 3, POSITIVE, NONE,     \
      "Index of refraction of the boundary above the medium.")                             \
    X(reflectionGain, FLOAT, GLASS, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,                     \
      "Scale of the glass lobe's reflection.")                                             \
    X(refractionGain, FLOAT, GLASS, WEIGHT, 0, 0, 0, 0, 1, NONNEG, NONE,                     \
      "Scale of the glass lobe's refraction.")                                             \
    X(refractionColor, COLOR, GLASS, LINEAR, 1, 1, 1, 0, 1, NONNEG, NONE,                    \
      "Tint of the refracted light.")                                                      \
    X(glassRoughness, FLOAT, GLASS, ALPHA, 0.1f, 0, 0, 0, 1, NONE, NONE,                     \
      "Roughness of the glass interface (alpha = r^2).")                                   \
    X(glassAnisotropy, FLOAT, GLASS, LINEAR, 0, 0, 0, -1, 1, NONE, NONE,                     \
      "Anisotropy of the glass interface.")                                                \
    X(glassIor, FLOAT, GLASS, LINEAR, 1.5f, 0, 0, 1, 4, POSITIVE, NONE,                      \
      "The one index of refraction used for both reflection and refraction.")             \
    X(hairColorSource, ENUM, HAIR, NONE, 0, 0, 0, 0, 3, NONE, HAIR_COLOR,                   \
      "Where the fibre absorption comes from: fibre (hairColor is the single-fibre "       \
      "colour), absorption (hairAbsorption as given), melanin (hairEumelanin and "         \
      "hairPheomelanin) or volume (hairColor is the perceived colour of a groom).")       \
    X(hairColor, COLOR, HAIR, LINEAR, 0.5f, 0.5f, 0.5f, 0, 1, NONNEG, NONE,                  \
      "Fibre colour (hairColorSource fibre) or perceived groom colour (volume).")          \
    X(hairAbsorption, COLOR, HAIR, LINEAR, 0, 0, 0, 0, 10000, NONNEG, NONE,                  \
      "Absorption coefficient sigma_a per unit fibre radius (hairColorSource absorption).")\
    X(hairEumelanin, FLOAT, HAIR, LINEAR, 0, 0, 0, 0, 100, NONNEG, NONE,                     \
      "Eumelanin concentration (melanin): about 0.3 blond, 1.3 brown, 8 black.")          \
    X(hairPheomelanin, FLOAT, HAIR, LINEAR, 0, 0, 0, 0, 100, NONNEG, NONE,                   \
      "Pheomelanin concentration (melanin): red hair.")                                   \
    X(hairIor, FLOAT, HAIR, LINEAR, 1.55f, 0, 0, 1, 3, POSITIVE, NONE,                       \
      "Index of refraction of the fibre.")                                                 \
    X(hairCuticleTilt, FLOAT, HAIR, LINEAR, 2, 0, 0, -10, 10, NONE, NONE,                    \
      "Tilt of the cuticle scales in degrees (R shifts by -2x, TT by +x, TRT by +4x).")    \
    X(hairLongitudinalRoughness, FLOAT, HAIR, LINEAR, 0.3f, 0, 0, 0, 1, NONE, NONE,          \
      "Longitudinal roughness beta_m (the width of the highlights along the fibre).")     \
    X(hairAzimuthalRoughness, FLOAT, HAIR, LINEAR, 0.3f, 0, 0, 0, 1, NONE, NONE,             \
      "Azimuthal roughness beta_n (the spread around the fibre).")                        \
    X(hairGlintGain, FLOAT, HAIR, LINEAR, 0.5f, 0, 0, 0, 1, NONNEG, NONE,                    \
      "Fraction of the TRT energy moved into the two glint peaks.")                        \
    X(hairGlintWidth, FLOAT, HAIR, LINEAR, 15, 0, 0, 1, 60, POSITIVE, NONE,                  \
      "Full width at half maximum of each glint peak in azimuth, in degrees.")            \
    X(hairResidualGain, FLOAT, HAIR, WEIGHT, 1, 0, 0, 0, 1, NONNEG, NONE,                    \
      "Gain of the residual diffuse lobe (the energy R, TT, TRT and glints leave).")      \
    X(hairResidualModel, ENUM, HAIR, NONE, 0, 0, 0, 0, 1, NONE, HAIR_RESIDUAL,               \
      "Shape of the residual lobe: zinke (Lambertian cylinder) or kajiya (Kajiya-Kay).")   \
    X(hairEnergyCompensation, FLOAT, HAIR, LINEAR, 1, 0, 0, 0, 1, NONNEG, NONE,              \
      "Strength of the hair's energy compensation: the residual takes the energy of "      \
      "paths with three or more internal segments (0 off, 1 full).")                      \
    X(hairGainR, FLOAT, HAIR, WEIGHT, 1, 0, 0, 0, 1, NONNEG, NONE,                           \
      "Gain of R, the reflection off the cuticle.")                                        \
    X(hairGainTT, FLOAT, HAIR, WEIGHT, 1, 0, 0, 0, 1, NONNEG, NONE,                          \
      "Gain of TT, the transmission through the fibre.")                                   \
    X(hairGainTRT, FLOAT, HAIR, WEIGHT, 1, 0, 0, 0, 1, NONNEG, NONE,                         \
      "Gain of TRT and of the glints, the internal reflection.")                           \
    X(presence, FLOAT, GLOBAL, LINEAR, 1, 0, 0, 0, 1, NONNEG, NONE,                          \
      "Geometric presence (cut-out opacity) of the whole surface.")                        \
    X(specularEnergyCompensation, FLOAT, GLOBAL, LINEAR, 0, 0, 0, 0, 1, NONNEG, NONE,        \
      "Strength of the speculars' energy compensation (0 off, 1 full).")                  \
    X(clearcoatEnergyCompensation, FLOAT, GLOBAL, LINEAR, 0, 0, 0, 0, 1, NONNEG, NONE,       \
      "Strength of the clearcoat's energy compensation (0 off, 1 full).")

/* Parameter ids: MTL_P_diffuseGain, ... */
typedef enum mtl_param_id {
#define MTL_X_(name, ...) MTL_P_##name,
    MTL_PARAM_LIST(MTL_X_)
#undef MTL_X_
    MTL_PARAM_COUNT
} mtl_param_id;

/* An RGB triple in the scene-linear working space. */
typedef struct mtl_rgb {
    float r, g, b;
} mtl_rgb;

#define MTL_FIELD_FLOAT_(name) float name;
#define MTL_FIELD_COLOR_(name) mtl_rgb name;
#define MTL_FIELD_ENUM_(name) int32_t name;

/* The flat parameter record. Every field is named, typed, documented and
 * defaulted by its row of MTL_PARAM_LIST above. All members are 4-byte words
 * with no padding, so the record is also an array of 32-bit slots. */
typedef struct mtl_params {
#define MTL_X_(name, type, ...) MTL_FIELD_##type##_(name)
    MTL_PARAM_LIST(MTL_X_)
#undef MTL_X_
} mtl_params;

/* Number of 32-bit slots in mtl_params. */
#define MTL_PARAM_SLOTS ((int)(sizeof(mtl_params) / 4))

/* One parameter's description, a row of the table in data form. */
typedef struct mtl_param_info {
    const char *name;     /* PxrSurface name */
    mtl_type type;
    mtl_lobe lobe;
    mtl_blend blend;
    float def[3];         /* default; an enum's index is def[0] */
    float lo, hi;         /* documented range */
    mtl_hard hard;        /* impossible values */
    mtl_enumset enumset;  /* word set of an enum */
    uint32_t slot;        /* first 32-bit slot in mtl_params */
    uint32_t slots;       /* 1, or 3 for a colour */
    const char *doc;
} mtl_param_info;

/* The row for `id`; id must be < MTL_PARAM_COUNT. */
const mtl_param_info *mtl_param_get(mtl_param_id id);

/* The id of the parameter called `name` (length `len`), or -1. */
int mtl_param_find(const char *name, uint32_t len);

/* The lobe's name ("diffuse", ..., "global"), or NULL for an invalid lobe. */
const char *mtl_lobe_name(mtl_lobe lobe);

/* The lobe called `name` (length `len`), or -1. */
int mtl_lobe_find(const char *name, uint32_t len);

/* Number of words in an enum set, and word `index` (NULL when out of range).
 * The word is returned with its length in *len (words are not NUL-terminated). */
int mtl_enum_word_count(mtl_enumset set);
const char *mtl_enum_word(mtl_enumset set, int index, uint32_t *len);

/* Index of `word` in `set`, or -1. */
int mtl_enum_find(mtl_enumset set, const char *word, uint32_t len);

/* Write every parameter's default into *p. */
void mtl_params_default(mtl_params *p);

/* Generic access by id. mtl_params_get writes the value into out[0..slots-1]
 * (an enum as its index in float form); mtl_params_set stores v[0..slots-1]
 * (an enum from the index in v[0], which the caller has validated). */
void mtl_params_get(const mtl_params *p, mtl_param_id id, float out[3]);
void mtl_params_set(mtl_params *p, mtl_param_id id, const float v[3]);

/* Channels of a slope-moment map and moment parameters per specular lobe. */
#define MTL_BUMP_MOMENTS 5

/* The id of moment `k` (0..4: E[x], E[y], E[x^2], E[y^2], E[xy], the channel
 * order of `mtl b2r` maps) of `lobe` (specular, roughSpecular or clearcoat),
 * or -1 for another lobe or k. */
int mtl_bump_param(mtl_lobe lobe, int k);

/* The moment index 0..4 of parameter `id`, or -1 when it is no moment. */
int mtl_bump_moment_of(mtl_param_id id);

/* A CRC-32 of the table's names, types and order: two builds whose schemas
 * differ in any way have different hashes. */
uint32_t mtl_schema_hash(void);

#ifdef __cplusplus
}
#endif

#endif /* MTL_SCHEMA_H */
