/*
 * tools/sss/sss_main.c - mtl_sss: the subsurface tool (README.md here).
 *   mtl_sss table OUT.c [--effort X] [--threads N]   the walk's inversion table
 *   mtl_sss chart OUT_DIR [--effort X]                cost against error of the models
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sss_tool.h"

static int usage(void)
{
    fprintf(stderr, "usage: mtl_sss table OUT.c [--effort X] [--threads 1|2]\n"
                    "       mtl_sss chart OUT_DIR [--effort X]\n");
    return 2;
}

int main(int argc, char **argv)
{
    if (argc < 3)
        return usage();
    sss_options o = {1, 1};
    for (int i = 3; i < argc; i++) {
        char *end = NULL;
        if (strcmp(argv[i], "--effort") == 0 && i + 1 < argc) {
            o.effort = strtod(argv[++i], &end);
            if (*end || !(o.effort > 0 && o.effort <= 100)) {
                fprintf(stderr, "mtl_sss: --effort: expected a number in (0, 100], got '%s'\n", argv[i]);
                return 2;
            }
        } else if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
            o.threads = (int)strtol(argv[++i], &end, 10);
            if (*end || (o.threads != 1 && o.threads != 2)) {
                fprintf(stderr, "mtl_sss: --threads: expected 1 or 2, got '%s'\n", argv[i]);
                return 2;
            }
        } else {
            fprintf(stderr, "mtl_sss: unknown argument '%s'\n", argv[i]);
            return usage();
        }
    }
    if (strcmp(argv[1], "table") == 0)
        return sss_table_write(argv[2], &o) == 0 ? 0 : 1;
    if (strcmp(argv[1], "chart") == 0)
        return sss_chart_write(argv[2], &o) == 0 ? 0 : 1;
    return usage();
}
