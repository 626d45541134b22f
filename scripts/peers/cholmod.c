/* CHOLMOD (SuiteSparse) supernodal LL^T on a Matrix Market lower triangle (as `fem modal
 * --mtx DIR` writes K.mtx), METIS ordering (CHOLMOD's NESDIS with argument 2).
 * Prints the analysis, four numeric factorisations and three 6-column solves.
 * Built and run by scripts/peer_solvers; not part of CI. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <suitesparse/cholmod.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: cholmod K.mtx [nesdis]\n");
        return 2;
    }
    cholmod_common c;
    cholmod_start(&c);
    FILE *f = fopen(argv[1], "r");
    if (!f) { perror(argv[1]); return 1; }
    cholmod_sparse *a = cholmod_read_sparse(f, &c);
    fclose(f);
    if (!a) { fprintf(stderr, "cannot read %s\n", argv[1]); return 1; }
    c.nmethods = 1;
    c.method[0].ordering = argc > 2 ? CHOLMOD_NESDIS : CHOLMOD_METIS;
    c.supernodal = CHOLMOD_SUPERNODAL;
    double t0 = now();
    cholmod_factor *l = cholmod_analyze(a, &c);
    printf("cholmod %s: analysis %.3f s, nnz(L) %.0f, %.3g flop\n",
           argc > 2 ? "NESDIS" : "METIS", now() - t0, c.lnz, c.fl);
    for (int r = 0; r < 4; r++) {
        t0 = now();
        cholmod_factorize(a, l, &c);
        double t = now() - t0;
        printf("  factorisation %.3f s (%.1f GFLOP/s, status %d)\n", t, c.fl / t / 1e9, c.status);
    }
    cholmod_dense *b = cholmod_ones(a->nrow, 6, CHOLMOD_REAL, &c);
    for (int r = 0; r < 3; r++) {
        t0 = now();
        cholmod_dense *x = cholmod_solve(CHOLMOD_A, l, b, &c);
        printf("  6-column solve %.1f ms\n", (now() - t0) * 1e3);
        cholmod_free_dense(&x, &c);
    }
    cholmod_free_dense(&b, &c);
    cholmod_free_factor(&l, &c);
    cholmod_free_sparse(&a, &c);
    cholmod_finish(&c);
    return 0;
}
