/* The floor of issue 23 in C: fshv's `WaveField::floor_workload` (crates/fshv-core/src/
 * sea/field.rs) with glibc's sin/cos, to compare fshv's polynomial sine/cosine with
 * glibc's vector math (libmvec) doing the same sums on the same machine.
 *
 * The work: 24,000 wave moments (4 RK4 stages x 6,000 ticks of a 60 s run) at states
 * along a turn, t_k = 0.0025 k s, X = 23.15 t, Y = 0.3 t, psi = 0.01 t; each the two
 * strip sums of MODEL.md section 8 over the sea's components j,
 *
 *   theta_j = k_j (X cos mu_j + Y sin mu_j) - omega_j t + eps_j
 *   s_j     = sin mu_j cos psi - cos mu_j sin psi                 ( = sin(mu_j - psi) )
 *   alpha_R = sum_j gain_R,j cos(theta_j) s_j
 *   alpha_A = sum_j gain_A,j cos(theta_j) sin(k_j y_f s_j)
 *
 * then tau_w = B [alpha_R, alpha_A]; the checksum is the sum of the 24,000 roll moments,
 * which `profile_run N time` prints for fshv's floor too (the same number to ~1e-12
 * relative: here the sums may be reassociated by -ffast-math). The components and
 * constants are read from a file written by components.py (the same sea as the floor's:
 * ITTC, Hs 1.5 m, 50 components towards 30 deg, seed 1; fshv's default plant and wave
 * geometry), and the per-component constants are hoisted as WaveField::new does.
 *
 * Built twice by run.sh from this one source:
 *   vector: gcc -O3 -ffast-math -march=native -fopenmp-simd  (the loop over j calls
 *           libmvec's _ZGVdN4v_cos / _ZGVdN4v_sin: 4 lanes of AVX2)
 *   scalar: gcc -O3 -march=native                            (one libm call a lane)
 *
 * Usage: wave_sums DATA_FILE [REPEATS]   prints the best and the median wall-clock time
 * of REPEATS floors (as profile_run's `time` mode measures), the best thread CPU time, ms.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#ifndef LABEL
#define LABEL "wave_sums"
#endif

#define GRAVITY 9.81
#define MAXN 4096
#define MOMENTS 24000

static double k_[MAXN], w_[MAXN], ph_[MAXN], cm_[MAXN], sm_[MAXN], ky_[MAXN], gr_[MAXN], ga_[MAXN];
static int n_;
static double b00, b01;

/* tau_w(t, x, y, psi)[0]: the roll moment. noinline: one call a moment, as in fshv. */
__attribute__((noinline)) static double roll_moment(double t, double x, double y, double psi)
{
    const double sp = sin(psi), cp = cos(psi);
    double ar = 0.0, aa = 0.0;
#pragma omp simd reduction(+ : ar, aa)
    for (int j = 0; j < n_; j++) {
        const double theta = k_[j] * (x * cm_[j] + y * sm_[j]) - w_[j] * t + ph_[j];
        const double s = sm_[j] * cp - cm_[j] * sp;
        const double ct = cos(theta);
        ar += gr_[j] * ct * s;
        aa += ga_[j] * ct * sin(ky_[j] * s);
    }
    return b00 * ar + b01 * aa;
}

static double floor_workload(void)
{
    double acc = 0.0;
    for (int k = 0; k < MOMENTS; k++) {
        /* volatile: t is not known at compile time, as black_box(t) in fshv */
        volatile double tv = (double)k * 0.0025;
        const double t = tv;
        acc += roll_moment(t, 23.15 * t, 0.3 * t, 0.01 * t);
    }
    return acc;
}

static double clock_ms(clockid_t clock)
{
    struct timespec ts;
    clock_gettime(clock, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

static int cmp(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: %s DATA_FILE [REPEATS]\n", argv[0]);
        return 2;
    }
    const int reps = argc > 2 ? atoi(argv[2]) : 20;
    FILE *f = fopen(argv[1], "r");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    /* n u0 kappa_r kappa_a d_s d_f y_f b00 b01 b10 b11, then n lines omega a mu eps */
    double u0, kr, ka, ds, df, yf, b10, b11;
    if (fscanf(f, "%d %lf %lf %lf %lf %lf %lf %lf %lf %lf %lf", &n_, &u0, &kr, &ka, &ds, &df,
               &yf, &b00, &b01, &b10, &b11) != 11 || n_ < 1 || n_ > MAXN) {
        fprintf(stderr, "%s: bad header\n", argv[1]);
        return 1;
    }
    for (int j = 0; j < n_; j++) {
        double w, a, mu, eps;
        if (fscanf(f, "%lf %lf %lf %lf", &w, &a, &mu, &eps) != 4) {
            fprintf(stderr, "%s: bad component %d\n", argv[1], j);
            return 1;
        }
        const double k = w * w / GRAVITY;
        k_[j] = k;
        w_[j] = w;
        ph_[j] = eps;
        cm_[j] = cos(mu);
        sm_[j] = sin(mu);
        gr_[j] = kr * a * w * exp(-k * ds) / u0;
        ga_[j] = ka * a * w * exp(-k * df) / u0;
        ky_[j] = k * yf;
    }
    fclose(f);
    if (reps < 1) {
        fprintf(stderr, "REPEATS must be at least 1\n");
        return 2;
    }
    double *wall = malloc(sizeof(double) * reps), *cpu = malloc(sizeof(double) * reps);
    double sum = floor_workload(); /* warm-up, and the checksum */
    for (int r = 0; r < reps; r++) {
        const double w0 = clock_ms(CLOCK_MONOTONIC), c0 = clock_ms(CLOCK_THREAD_CPUTIME_ID);
        const double s = floor_workload();
        cpu[r] = clock_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
        wall[r] = clock_ms(CLOCK_MONOTONIC) - w0;
        if (s != sum) /* the same work every time: uses the result */
            fprintf(stderr, "repeat %d: checksum %.17g differs\n", r, s);
    }
    qsort(wall, reps, sizeof(double), cmp);
    qsort(cpu, reps, sizeof(double), cmp);
    /* wall clock first: what profile_run's `time` mode measures (std::time::Instant) */
    printf("%s: %d moments x %d components, best %.3f ms, median %.3f ms (of %d, wall clock; "
           "thread CPU time best %.3f ms); checksum %.12e\n",
           LABEL, MOMENTS, n_, wall[0], wall[reps / 2], reps, cpu[0], sum);
    free(wall);
    free(cpu);
    return 0;
}
