/*
 * tools/study/study.h - the accuracy-against-cost study of issue 5: each
 * chart is one function that computes its numbers, prints a summary on
 * stdout, and writes chartN.svg and chartN.csv into the output folder.
 * Charts 1 and 2 measure the runtime's energy compensation through the
 * public API (they measure whatever the runtime does; nothing is fitted).
 */
#ifndef MTL_STUDY_H
#define MTL_STUDY_H

typedef struct study_options {
    const char *out_dir; /* folder for the SVG and CSV files (must exist) */
    double effort;       /* multiplies sample counts; 1 = the documented run */
    unsigned threads;    /* reserved; every chart runs on one thread (timings) */
} study_options;

/* Chart 1: directional albedo E(mu) of a white (Fresnel 1) rough conductor,
 * GGX and Beckmann, alpha 0.05..1, specularEnergyCompensation 0 and 1.
 * Returns 0, or -1 after a message on stderr. */
int study_chart1(const study_options *o);

/* Chart 2: car paint (clearcoat over a metallic base), the fast model with
 * compensation off and on against the physical stack (ref_stack): albedo
 * and BRDF-slice error against cost per sample. Returns 0 or -1. */
int study_chart2(const study_options *o);

/* Chart 3: parameter-space "over" per blend domain against closure-space
 * mixing. Returns 0, or -1 after a message on stderr. */
int study_chart3(const study_options *o);

/* Chart 4: lobe-selection strategies, with and without one-sample MIS:
 * RMSE of a McQueen ball against a high-sample reference, against time. */
int study_chart4(const study_options *o);

/* "<out_dir>/<name>" into buf. */
void study_path(const study_options *o, const char *name, char *buf, unsigned long cap);

#endif /* MTL_STUDY_H */
