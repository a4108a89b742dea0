/*
 * tools/fit/fit_pool.h - the thread pool of mtl_fit and mtl_fit_trap.
 */
#ifndef MTL_FIT_POOL_H
#define MTL_FIT_POOL_H

/* Call fn(ctx, i) for every i in [0, n) on `threads` threads (clamped to
 * [1, 64]; the caller's thread is one of them), each i exactly once, in no
 * particular order; returns when all are done. fn must be safe to run
 * concurrently for different i. */
void fit_parallel(long n, int threads, void (*fn)(void *ctx, long i), void *ctx);

#endif /* MTL_FIT_POOL_H */
