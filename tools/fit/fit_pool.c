/*
 * tools/fit/fit_pool.c - fit_parallel (fit_pool.h): workers take the next
 * index from one atomic counter.
 */
#include <pthread.h>
#include <stdatomic.h>

#include "fit_pool.h"

#define FIT_MAX_THREADS 64

typedef struct pool {
    long n;
    void (*fn)(void *ctx, long i);
    void *ctx;
    atomic_long next;
} pool;

static void *worker(void *arg)
{
    pool *p = arg;
    for (long i; (i = atomic_fetch_add(&p->next, 1)) < p->n;)
        p->fn(p->ctx, i);
    return NULL;
}

void fit_parallel(long n, int threads, void (*fn)(void *ctx, long i), void *ctx)
{
    pthread_t t[FIT_MAX_THREADS];
    pool p = {n, fn, ctx, 0};
    int nt = threads < 1 ? 1 : (threads > FIT_MAX_THREADS ? FIT_MAX_THREADS : threads);
    int started = 0;
    for (int i = 1; i < nt; i++)
        started += pthread_create(&t[started], NULL, worker, &p) == 0;
    worker(&p);
    for (int i = 0; i < started; i++)
        pthread_join(t[i], NULL);
}
