/*
 * compiler/src/main.c - `mtl`, the command-line driver: the table of
 * subcommands, the top-level help and version, and dispatch.
 *
 *   mtl check FILE...        parse, check and lower every surface
 *   mtl compile FILE [opts]  compile one surface to a block (.mtlb or JSON)
 *   mtl info FILE.mtlb       print a block file as JSON
 *   mtl eval FILE --wo --wi  a block's BSDF at one pair of directions
 *   mtl albedo FILE --mu M   its directional albedo by Monte Carlo
 *   mtl bench                runtime timings per lobe and material
 *   mtl preview FILE -o PNG  path-traced material ball (or contact sheet)
 *   mtl texgen KIND -o OUT   procedural sticker, dirt and flake textures
 *   mtl b2r MAP -o OUT.tx    LEAN slope-moment MIP map for Bump-To-Roughness
 *   mtl help [COMMAND]       usage
 *
 * Every command's help, accepted options and handler come from the one table
 * below, so the help text and the dispatch cannot drift apart.
 */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "mtl/block.h"

#ifndef MTL_VERSION
#define MTL_VERSION "unknown"
#endif

/* Options every command that compiles text accepts. */
#define COMPILE_INPUT_OPTIONS                                                        \
    (CLI_OPT_BIT(CLI_OPT_HELP) | CLI_OPT_BIT(CLI_OPT_INCLUDE) | CLI_OPT_BIT(CLI_OPT_STDLIB) | \
     CLI_OPT_BIT(CLI_OPT_WERROR) | CLI_OPT_BIT(CLI_OPT_SANDBOX))

/* Options of the commands that load a block and evaluate it. */
#define EVAL_INPUT_OPTIONS                                                               \
    (COMPILE_INPUT_OPTIONS | CLI_OPT_BIT(CLI_OPT_SURFACE) | CLI_OPT_BIT(CLI_OPT_SET) |     \
     CLI_OPT_BIT(CLI_OPT_JSON) | CLI_OPT_BIT(CLI_OPT_UV))

static const cli_command command_table[] = {
    {"check", "parse and check files, lowering every surface", "FILE... [options]",
     "Parse and type-check each FILE and everything it imports, and lower every\n"
     "surface it defines (or its single material) without writing anything.\n"
     "Diagnostics go to stderr; nothing is printed on success.",
     "FILE", 1, 0, COMPILE_INPUT_OPTIONS, cli_run_check},
    {"compile", "compile one surface into a block (.mtlb file or JSON)", "FILE [options]",
     "Compile one surface of FILE (the first, or the one --surface names; a file\n"
     "with no surface and one material compiles as a one-layer surface of it) into\n"
     "one flat PxrSurface parameter block. With -o the block is written to a file\n"
     "(atomically; on any error the file is not touched); with --json, or with\n"
     "neither, the block is printed as JSON. --set overrides apply in order after\n"
     "lowering: a value outside a parameter's documented range is clamped with a\n"
     "warning, an impossible one is an error.",
     "FILE", 1, 1,
     COMPILE_INPUT_OPTIONS | CLI_OPT_BIT(CLI_OPT_SURFACE) | CLI_OPT_BIT(CLI_OPT_OUTPUT) |
         CLI_OPT_BIT(CLI_OPT_JSON) | CLI_OPT_BIT(CLI_OPT_SET),
     cli_run_compile},
    {"info", "print a block file (.mtlb) as JSON", "FILE.mtlb",
     "Read and validate the block file FILE.mtlb (format version, schema,\n"
     "checksum, values) and print it as JSON.",
     "FILE.mtlb", 1, 1, CLI_OPT_BIT(CLI_OPT_HELP), cli_run_info},
    {"eval", "evaluate a block's BSDF for one pair of directions",
     "FILE --wo X,Y,Z --wi X,Y,Z [options]",
     "Set up the BSDF of FILE (a .mtlb block file is read, anything else is\n"
     "compiled) in the local frame: normal +z, tangent +x. --wo and --wi are\n"
     "normalised. Prints the BSDF value f(wo, wi) without the cosine, the pdf of\n"
     "sampling wi from wo, the reverse pdf of sampling wo from wi, and each\n"
     "active lobe's value with its selection probability for wo.",
     "FILE", 1, 1, EVAL_INPUT_OPTIONS | CLI_OPT_BIT(CLI_OPT_WO) | CLI_OPT_BIT(CLI_OPT_WI),
     cli_run_eval},
    {"albedo", "estimate a block's directional albedo by Monte Carlo", "FILE --mu M [options]",
     "Estimate the directional albedo of FILE's BSDF (read or compiled as for\n"
     "'mtl eval') for wo in the xz plane at cos(theta_o) = M: reflection,\n"
     "transmission and total, RGB, each with its standard error. The bsdf\n"
     "estimator averages f |cos| / pdf over the BSDF's own samples (delta lobes\n"
     "included); the uniform estimator samples the sphere uniformly and evaluates\n"
     "(an independent check; it cannot see delta lobes). The result is the same\n"
     "for the same --seed.",
     "FILE", 1, 1,
     EVAL_INPUT_OPTIONS | CLI_OPT_BIT(CLI_OPT_MU) | CLI_OPT_BIT(CLI_OPT_SAMPLES) |
         CLI_OPT_BIT(CLI_OPT_SEED) | CLI_OPT_BIT(CLI_OPT_ESTIMATOR),
     cli_run_albedo},
    {"bench", "time BSDF setup, eval, sample and pdf per lobe and material", "[options]",
     "Time the runtime, single-threaded, in nanoseconds per call (the median of\n"
     "--repeat timed runs): setup, eval, sample and pdf of each lobe alone, of\n"
     "each standard material (the *.mtl files of --stdlib, default the source\n"
     "tree's stdlib_materials), and for the McQueen car paint the work of one\n"
     "path vertex (setup, one sample, one eval). Prints the machine and the\n"
     "command line with the table. --filter TEXT times only the cases whose\n"
     "name contains TEXT (for profiling one case).",
     "", 0, 0,
     CLI_OPT_BIT(CLI_OPT_HELP) | CLI_OPT_BIT(CLI_OPT_JSON) | CLI_OPT_BIT(CLI_OPT_REPEAT) |
         CLI_OPT_BIT(CLI_OPT_STDLIB) | CLI_OPT_BIT(CLI_OPT_FILTER),
     cli_run_bench},
    {"preview", "path-trace a material ball (or a contact sheet) to PNG and EXR",
     "FILE -o OUT.png [--exr OUT.exr] [options]",
     "Render FILE (a .mtl file is compiled, a .mtlb block read; --surface and --set\n"
     "apply) on a material ball: a unit sphere on a grey checker ground, lit by an\n"
     "environment (--env: an equirectangular EXR or HDR file, the built-in 'studio'\n"
     "or 'sky' (daylight with a sun), or 'furnace', a uniform white light with no\n"
     "ground). Unidirectional path tracing, BSDF and light sampling combined by MIS,\n"
     "Russian roulette after 3 bounces, at most --max-depth bounces. The same --seed\n"
     "gives the same image for any --threads. -o writes 8 bits through the OCIO\n"
     "--view (the project's config.ocio unless $OCIO names another); --exr writes\n"
     "scene-linear floats. --aov adds one image per lobe (lobe names; 'all': every\n"
     "active lobe and every layer mask) or per layer mask ('mask': every layer's;\n"
     "'mask.NAME': one, NAME being the layer's material, then NAME.2, NAME.3, ...\n"
     "bottom to top when layers share a material): EXR layers with --exr, else\n"
     "OUT.LOBE.png and OUT.mask.NAME.png files. A mask image is the layer's mask\n"
     "times the ball's coverage of the pixel: data, written raw (clamped to [0, 1],\n"
     "no --view). Masks need a .mtl FILE (a .mtlb block keeps no layers) and --scene\n"
     "ball. --scene grid renders a labelled contact sheet of every surface of FILE,\n"
     "of every .mtl file when FILE is a folder, or of the standard library for FILE\n"
     "'stdlib'; --size is then the whole sheet (hair surfaces are left out). A hair\n"
     "material (a 'hair' block) renders on a ball of procedural fibres (--scene hair,\n"
     "its default): 5000 curves grown from a sphere, path-traced with the fibre\n"
     "model; --shadows off lights every fibre unoccluded (direct light only).\n"
     "Progress goes to stderr on a terminal, then the time and camera samples per\n"
     "second. Nothing is written when anything fails or the render is interrupted\n"
     "(Ctrl-C: exit 130).\n"
     "--subsurface: 'auto' traces the subsurface lobe's BSSRDF (probe rays, or a\n"
     "random walk for pathTraced) and blends it to its Lambert equivalent where\n"
     "the mean free path is below the pixel footprint; 'bssrdf' never blends;\n"
     "'lambert' renders what a renderer embedding only mtl/bsdf.h gets.",
     "FILE", 1, 1,
     COMPILE_INPUT_OPTIONS | CLI_OPT_BIT(CLI_OPT_SURFACE) | CLI_OPT_BIT(CLI_OPT_SET) |
         CLI_OPT_BIT(CLI_OPT_OUTPUT) | CLI_OPT_BIT(CLI_OPT_EXR) | CLI_OPT_BIT(CLI_OPT_SIZE) |
         CLI_OPT_BIT(CLI_OPT_SPP) | CLI_OPT_BIT(CLI_OPT_ENV) | CLI_OPT_BIT(CLI_OPT_SCENE) |
         CLI_OPT_BIT(CLI_OPT_THREADS) | CLI_OPT_BIT(CLI_OPT_SEED) | CLI_OPT_BIT(CLI_OPT_VIEW) |
         CLI_OPT_BIT(CLI_OPT_AOV) | CLI_OPT_BIT(CLI_OPT_MAX_DEPTH) | CLI_OPT_BIT(CLI_OPT_SHADOWS) |
         CLI_OPT_BIT(CLI_OPT_SUBSURFACE),
     cli_run_preview},
    {"texgen", "make a procedural texture: sticker, dirt, flakes or scratches",
     "KIND -o OUT [options]",
     "Write the procedural texture KIND to OUT through OpenImageIO (atomically):\n"
     "'sticker', a one-channel mask of a bold \"95\" in a rounded badge outline;\n"
     "'dirt', a one-channel mask of noise gathered in crevices and toward the\n"
     "bottom (the ground); 'flakes', a tangent-space normal map of metallic flakes\n"
     "and fine directional scratches, encoded (n + 1) / 2 with x along +s and y\n"
     "along +t (down), for 'mtl b2r'; 'scratches', the scratches alone (a clear\n"
     "coat's wear), the same kind of normal map. --size N (or NxN, default 512)\n"
     "and --seed S (default 1) fix the texels. OUT's extension picks the format:\n"
     ".png 8-bit (16-bit for normal maps), .tx a float MIP texture, others (.exr,\n"
     ".tif) float.",
     "KIND", 1, 1,
     CLI_OPT_BIT(CLI_OPT_HELP) | CLI_OPT_BIT(CLI_OPT_OUTPUT) | CLI_OPT_BIT(CLI_OPT_SIZE) |
         CLI_OPT_BIT(CLI_OPT_SEED),
     cli_run_texgen},
    {"b2r", "make a Bump-To-Roughness (LEAN) slope-moment MIP map", "MAP -o OUT.tx",
     "Read MAP, a tangent-space normal map (3 or more channels, encoded (n + 1) / 2,\n"
     "x along +s, y along +t) or a height map (1 or 2 channels; heights in texels:\n"
     "a height of 1 is one texel's width; slopes by central differences,\n"
     "periodic), and write OUT.tx, a float MIP texture of the five slope moments\n"
     "E[x], E[y], E[x^2], E[y^2], E[xy] (channels mean_x, mean_y, xx, yy, xy) of\n"
     "the microfacet slopes (-nx/nz, -ny/nz). Its levels are plain averages, so a\n"
     "filtered lookup gives the moments of the footprint; the runtime turns them\n"
     "and a lobe's roughness into an anisotropic roughness and a mean normal\n"
     "(docs/textures.md). Open it with colour space \"raw\".",
     "MAP", 1, 1, CLI_OPT_BIT(CLI_OPT_HELP) | CLI_OPT_BIT(CLI_OPT_OUTPUT), cli_run_b2r},
    {"help", "show the usage of mtl or of one command", "[COMMAND]",
     "Show the list of commands, or the usage of COMMAND.",
     "COMMAND", 0, 1, CLI_OPT_BIT(CLI_OPT_HELP), cli_run_help},
};

#define COMMAND_COUNT (sizeof command_table / sizeof command_table[0])

static const cli_command *find_command(const char *name)
{
    for (size_t i = 0; i < COMMAND_COUNT; i++)
        if (strcmp(command_table[i].name, name) == 0) return &command_table[i];
    return NULL;
}

static int unknown_command(const char *name)
{
    for (size_t i = 0; i < COMMAND_COUNT; i++)
        if (cli_is_close(name, command_table[i].name))
            return cli_usage_error(NULL, "unknown command '%s'; did you mean '%s'?", name,
                                   command_table[i].name);
    return cli_usage_error(NULL, "unknown command '%s'", name);
}

static int unknown_main_option(const char *arg)
{
    static const char *const main_options[] = {"help", "version"};
    const char *bare = arg + strspn(arg, "-");
    for (size_t i = 0; i < sizeof main_options / sizeof main_options[0]; i++)
        if (bare[0] && cli_is_close(bare, main_options[i]))
            return cli_usage_error(NULL, "unknown option '%s'; did you mean '--%s'?", arg,
                                   main_options[i]);
    return cli_usage_error(NULL, "unknown option '%s'", arg);
}

static void print_main_help(FILE *out)
{
    fputs("Usage: mtl COMMAND [options] [FILE...]\n\n"
          "Compile .mtl material-layering files into flat PxrSurface parameter blocks,\n"
          "and evaluate, sample and time the BSDFs of those blocks.\n\n"
          "Commands:\n",
          out);
    for (size_t i = 0; i < COMMAND_COUNT; i++)
        fprintf(out, "  %-10s%s\n", command_table[i].name, command_table[i].summary);
    fputs("\nOptions:\n"
          "  -h, --help  show this help and exit\n"
          "  --version   show the version and exit\n\n"
          "Run 'mtl help COMMAND' or 'mtl COMMAND --help' for the options of a command.\n"
          "Environment: MTL_STDLIB_DIR names the standard material folder (--stdlib\n"
          "overrides it); OCIO names the OpenColorIO config used by srgb().\n"
          "Exit status: 0 success, 1 bad input, 2 bad usage.\n",
          out);
}

static void print_version(FILE *out)
{
    fprintf(out, "mtl %s (block format %u, schema %08x)\n", MTL_VERSION, MTL_BLOCK_VERSION,
            (unsigned)mtl_schema_hash());
}

/* `mtl help [COMMAND]`: the usage of mtl, or of COMMAND, on stdout. */
int cli_run_help(const cli_command *cmd, const cli_args *args)
{
    if (args->file_count == 0) {
        print_main_help(stdout);
        return CLI_EXIT_OK;
    }
    const cli_command *topic = find_command(args->files[0]);
    if (!topic) return unknown_command(args->files[0]);
    cli_print_command_help(topic, stdout);
    return CLI_EXIT_OK;
}

static int run_command(const cli_command *cmd, int argc, char **argv)
{
    cli_args args;
    int rc = cli_args_parse(cmd, argc, argv, 2, &args);
    if (rc == CLI_EXIT_OK && args.help)
        cli_print_command_help(cmd, stdout);
    else if (rc == CLI_EXIT_OK)
        rc = cmd->run(cmd, &args);
    cli_args_free(&args);
    return rc;
}

static int finish(int rc)
{
    if (fflush(stdout) != 0 || ferror(stdout)) {
        fputs("mtl: error: cannot write standard output\n", stderr);
        return rc == CLI_EXIT_OK ? CLI_EXIT_INPUT : rc;
    }
    return rc;
}

/* Entry point: dispatch on argv[1]; see print_main_help for the commands. */
int main(int argc, char **argv)
{
    if (argc < 2) {
        print_main_help(stderr);
        return CLI_EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0) {
        print_main_help(stdout);
        return finish(CLI_EXIT_OK);
    }
    if (strcmp(name, "--version") == 0) {
        print_version(stdout);
        return finish(CLI_EXIT_OK);
    }
    if (name[0] == '-') return unknown_main_option(name);
    const cli_command *cmd = find_command(name);
    if (!cmd) return unknown_command(name);
    return finish(run_command(cmd, argc, argv));
}
