/*
 * compiler/src/cli.h - internals of the `mtl` command-line driver (not
 * installed): the option table, the parsed command line, the subcommand
 * record and the handlers.
 *
 * Unlike the libraries, the driver prints (diagnostics and usage errors to
 * stderr, results and help to stdout) and decides the exit status.
 */
#ifndef MTL_CLI_H
#define MTL_CLI_H

#include <stdint.h>
#include <stdio.h>

#include "mtl/block.h"
#include "mtl/compiler.h"

/* Exit statuses of `mtl`. */
enum {
    CLI_EXIT_OK = 0,    /* success */
    CLI_EXIT_INPUT = 1, /* bad input: an error diagnostic, an unreadable or invalid file */
    CLI_EXIT_USAGE = 2  /* bad usage: unknown command or option, missing argument */
};

/* X(ID, long name, short letter or 0, value name or NULL, help). One table
 * drives parsing, the --help text and the did-you-mean suggestions. */
#define CLI_OPTION_LIST(X)                                                                  \
    X(HELP, "help", 'h', NULL, "show this help and exit")                                   \
    X(SURFACE, "surface", 0, "NAME", "compile surface NAME, not the file's first")          \
    X(OUTPUT, "output", 'o', "OUT", "write the result to OUT atomically (compile: a .mtlb block; preview: the display image)")\
    X(JSON, "json", 0, NULL, "print the block as JSON (the default without -o)")            \
    X(INCLUDE, "include", 'I', "DIR", "also search DIR for imports (repeatable)")           \
    X(STDLIB, "stdlib", 0, "DIR", "take the standard materials from DIR")                   \
    X(SET, "set", 0, "NAME=VALUE", "set a block parameter after lowering (repeatable)")     \
    X(WERROR, "Werror", 0, NULL, "treat warnings as errors")                               \
    X(WO, "wo", 0, "X,Y,Z", "view direction wo in the local frame (normal +z)")             \
    X(WI, "wi", 0, "X,Y,Z", "light direction wi in the local frame (normal +z)")            \
    X(MU, "mu", 0, "M", "cosine of wo to the normal, in [-1, 1]")                           \
    X(SAMPLES, "samples", 0, "N", "number of samples (default 1e6)")                        \
    X(SEED, "seed", 0, "S", "seed of the random numbers (default 1)")                       \
    X(ESTIMATOR, "estimator", 0, "bsdf|uniform", "sample the BSDF (default) or the sphere") \
    X(REPEAT, "repeat", 0, "N", "timed repeats; the median is reported (default 5)")      \
    X(FILTER, "filter", 0, "TEXT", "only the cases whose name contains TEXT")             \
    X(EXR, "exr", 0, "OUT.exr", "also write the scene-linear image (and AOVs) as EXR")     \
    X(SIZE, "size", 0, "WxH", "image size in pixels (default 256x256)")                     \
    X(SPP, "spp", 0, "N", "camera samples per pixel (default 64)")                         \
    X(ENV, "env", 0, "FILE|studio|sky|furnace", "environment light (default studio)")          \
    X(SCENE, "scene", 0, "ball|grid|hair", "a ball, a contact sheet, or fibres (default ball; hair for hair)")\
    X(THREADS, "threads", 0, "N", "render threads (default: the online CPUs)")             \
    X(VIEW, "view", 0, "DISPLAY/VIEW", "OCIO display and view (default sRGB/Standard)")    \
    X(AOV, "aov", 0, "AOV,...", "AOV images: lobe names, mask, mask.NAME, or all")          \
    X(MAX_DEPTH, "max-depth", 0, "N", "most scattering events per path (default 8)")      \
    X(SHADOWS, "shadows", 0, "on|off", "hair scene: off lights fibres unoccluded (default on)")\
    X(UV, "uv", 0, "U,V", "surface coordinates a pattern program sees (default 0,0)")     \
    X(SANDBOX, "sandbox", 0, "DIR", "read imports and textures only from inside DIR (repeatable)") \
    X(SUBSURFACE, "subsurface", 0, "auto|bssrdf|lambert",                                    \
      "subsurface as the BSSRDF with its LOD (default), always the BSSRDF, or Lambert only")

typedef enum cli_option_id {
#define CLI_X_(id, ...) CLI_OPT_##id,
    CLI_OPTION_LIST(CLI_X_)
#undef CLI_X_
    CLI_OPT_COUNT
} cli_option_id;

/* Bit of an option in cli_command.options. */
#define CLI_OPT_BIT(id) (1u << (unsigned)(id))

/* A parsed command line; every string points into argv. */
typedef struct cli_args {
    const char **files;       /* positional arguments, in order */
    uint32_t file_count;
    const char **import_dirs; /* every -I, in order */
    uint32_t import_dir_count;
    const char **sandbox_dirs; /* every --sandbox DIR, in order (each an existing folder) */
    uint32_t sandbox_dir_count;
    const char **sets;        /* every --set NAME=VALUE, in order */
    uint32_t set_count;
    const char *surface;      /* --surface; NULL: the file's default */
    const char *output;       /* -o; NULL: no file */
    const char *stdlib_dir;   /* --stdlib; NULL: the library's default */
    int json;                 /* --json given */
    int warnings_as_errors;   /* --Werror given */
    int help;                 /* --help given: print the command's usage, nothing else */
    const char *value[CLI_OPT_COUNT]; /* the last value given to each option, or NULL */
    int argc;                 /* the whole command line, for commands that echo it */
    char **argv;
} cli_args;

typedef struct cli_command cli_command;

/* One subcommand: what `mtl --help` lists, what `mtl NAME --help` prints, what
 * the parser accepts, and the handler that runs it. */
struct cli_command {
    const char *name;        /* "compile" */
    const char *summary;     /* one line for the command list */
    const char *synopsis;    /* after "mtl NAME ": "FILE [options]" */
    const char *description; /* paragraph(s) printed by --help, '\n'-separated */
    const char *operand;     /* name of a positional argument in messages: "FILE" */
    uint32_t min_operands;   /* fewest positional arguments */
    uint32_t max_operands;   /* most positional arguments; 0: no limit */
    uint32_t options;        /* CLI_OPT_BIT of every accepted option */
    int (*run)(const cli_command *cmd, const cli_args *args); /* returns the exit status */
};

/* Parse argv[first..argc) for `cmd` into *out (which cli_args_free releases
 * in every case). Returns CLI_EXIT_OK, or CLI_EXIT_USAGE after printing the
 * error and a "Try 'mtl NAME --help'." hint to stderr. Stops at --help. */
int cli_args_parse(const cli_command *cmd, int argc, char **argv, int first, cli_args *out);

/* Free the arrays of *a and zero it. */
void cli_args_free(cli_args *a);

/* Print the usage text of `cmd` (synopsis, description, its options). */
void cli_print_command_help(const cli_command *cmd, FILE *out);

/* Print "mtl: error: <message>" and the "Try 'mtl NAME --help'." hint (or
 * "Try 'mtl --help'." when cmd is NULL) to stderr; returns CLI_EXIT_USAGE. */
int cli_usage_error(const cli_command *cmd, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* Print "mtl: error: <message>" to stderr; returns CLI_EXIT_INPUT. */
int cli_input_error(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* Optimal-string-alignment edit distance between a and b (insertions,
 * deletions, substitutions and adjacent transpositions each cost 1). Strings
 * longer than 63 bytes count as infinitely far (SIZE_MAX). */
size_t cli_edit_distance(const char *a, const char *b);

/* Whether `candidate` is close enough to `typed` to suggest it. */
int cli_is_close(const char *typed, const char *candidate);

/* The subcommand handlers (cli_commands.c and main.c). */
int cli_run_check(const cli_command *cmd, const cli_args *args);
int cli_run_compile(const cli_command *cmd, const cli_args *args);
int cli_run_info(const cli_command *cmd, const cli_args *args);
int cli_run_help(const cli_command *cmd, const cli_args *args);
int cli_run_eval(const cli_command *cmd, const cli_args *args);   /* cli_eval.c */
int cli_run_albedo(const cli_command *cmd, const cli_args *args); /* cli_eval.c */
int cli_run_bench(const cli_command *cmd, const cli_args *args);  /* cli_bench.c */
int cli_run_preview(const cli_command *cmd, const cli_args *args); /* cli_preview.c */
int cli_run_texgen(const cli_command *cmd, const cli_args *args);  /* cli_texgen.c */
int cli_run_b2r(const cli_command *cmd, const cli_args *args);     /* cli_b2r.c */

/* Load the block `path` names for a command that evaluates it: a file ending
 * in ".mtlb" is read and validated, anything else is compiled (--surface, -I,
 * --stdlib, --Werror apply, diagnostics go to stderr); then every --set applies
 * in order. Returns CLI_EXIT_OK, or CLI_EXIT_INPUT after printing the error.
 * (cli_commands.c) */
int cli_load_block(const cli_args *args, const char *path, mtl_block *out);

/* As cli_load_block; besides, when `keep` is not NULL, *keep receives the
 * compiler of a FILE that compiled (NULL for a .mtlb block and on failure),
 * for its layers (mtl_compiler_layer_info); the caller destroys it with
 * mtl_compiler_destroy. (cli_commands.c) */
int cli_load_block_keep(const cli_args *args, const char *path, mtl_block *out,
                        mtl_compiler **keep);

/* With --sandbox: refuse a block whose texture table names a file outside
 * every --sandbox folder (after symbolic links). Returns CLI_EXIT_OK, or
 * CLI_EXIT_INPUT after printing "mtl: error: PATH: texture ... is outside the
 * sandbox". (cli_sandbox.c) */
int cli_sandbox_check_block(const cli_args *args, const char *path, const mtl_block *b);

/* Parse `text`, the value of option --`option`, as a whole number in [lo, hi]
 * (decimal, or a float such as 1e6 that is a whole number). Returns
 * CLI_EXIT_OK, or CLI_EXIT_USAGE after printing the error. (cli_eval.c) */
int cli_parse_count(const cli_command *cmd, const char *option, const char *text, double lo,
                    double hi, uint64_t *out);

/* PCG32 (O'Neill 2014, "PCG: A Family of Simple Fast Space-Efficient
 * Statistically Good Algorithms for Random Number Generation", pcg32_random_r):
 * the commands' deterministic random numbers. */
typedef struct cli_rng {
    uint64_t state, inc;
} cli_rng;

static inline uint32_t cli_rng_next(cli_rng *r)
{
    uint64_t old = r->state;
    r->state = old * 6364136223846793005ull + r->inc;
    uint32_t xorshifted = (uint32_t)(((old >> 18u) ^ old) >> 27u);
    uint32_t rot = (uint32_t)(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
}

/* Seed as pcg32_srandom_r(seed, stream). */
static inline void cli_rng_seed(cli_rng *r, uint64_t seed, uint64_t stream)
{
    r->state = 0;
    r->inc = (stream << 1u) | 1u;
    cli_rng_next(r);
    r->state += seed;
    cli_rng_next(r);
}

/* A uniform float in [0, 1): the top 24 bits. */
static inline float cli_rng_float(cli_rng *r) { return (float)(cli_rng_next(r) >> 8) * 0x1p-24f; }

#endif /* MTL_CLI_H */
