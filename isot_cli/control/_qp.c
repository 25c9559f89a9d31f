/* The control tick's dense QP in one call (isot_cli.control._qp).

   solve(A, b, rho, G, h, x) -> status: the minimizer x of ||A x - b||^2 + rho ||x||^2 subject to G x <= h, by the
   dual active-set method of Goldfarb and Idnani (1983), the algorithm of eiquadprog (PlaCo's solver): the
   unconstrained minimizer first, then the most violated constraint is added, and active constraints whose
   multiplier would turn negative are dropped, until every constraint holds. The Cholesky factor of the Hessian
   H = A^T A + rho I and the QR factors of the active constraints' normals are updated by Givens rotations.

   A (m x n) and G (p x n) are C-contiguous float64 or None; x (n) receives the solution. Status:
   SOLVED 0; INFEASIBLE 1 (no x satisfies G x <= h, an added constraint is linearly dependent on the active
   ones, or G or h hold a NaN); NOT_CONVEX 2 (H is not positive definite, or A or b hold a NaN or an infinity). The caller falls back to eiquadprog on any status but 0.

   null_within(J, Z, tolerance, out) -> k: Z null(J Z), the next level's basis in the lexicographic cascade (Z None:
   the identity), into out[:n*k] as n x k (row-major). null(M) (m x f) is an orthonormal basis of M's null space,
   by Householder QR with column pivoting of M^T = Q R P^T: the rank r counts |R_ii| > tolerance x max(1, |R_00|),
   and the basis is the last f - r columns of Q.

   level(J, v, base, Z, rho, G, h, tolerance, relax, out) -> status: the depth-th level of the cascade, solved in
   z with qdot = base + Z z, into out (n): the least squares of ||J (base + Z z) - v||^2 + rho ||z||^2 first, kept
   when it satisfies G qdot <= h + relax; otherwise the QP in z with the rows G Z whose entries all fall below
   `tolerance` dropped (the levels above decided them) and the others relaxed by `relax`.

   joint_box(q, v, a, dt, P, bounds, ceiling): the intersection of every stack's four joint boxes. Their ceilings
   are evaluated operation for operation (so bit for bit) as constraints.py's JointLimits-, VelocityLimits-,
   AccelerationLimits- and JerkLimitsConstraint.ceiling do, and intersected with braking as CompiledStack._box
   describes, from their parameters P (BOX_ROWS x n, the rows of BoxParameter); bounds (2 x n) receives [l; u],
   ceiling (2n) [u; -l].

   Sizes are those of one control tick (n <= MAX_N joints, p <= MAX_P rows); no allocation, no LAPACK. */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <string.h>

#ifndef SOURCE_SHA256 /* setup.py defines it: the sha256 of this file */
#define SOURCE_SHA256 ""
#endif

#define MAX_N 16
#define MAX_P 256
#define MAX_ITERATIONS 1000

enum { SOLVED = 0, INFEASIBLE = 1, NOT_CONVEX = 2 };

typedef struct {
    int n, p;
    const double *G, *h;      /* constraints G x <= h, i.e. n_i^T x >= b_i with n_i = -G_i, b_i = -h_i */
    double J[MAX_N][MAX_N];   /* L^-T rotated: its first iq columns span the active normals */
    double R[MAX_N][MAX_N];   /* upper triangular: the active normals in J's basis */
    double d[MAX_N];          /* J^T n_p */
    double z[MAX_N];          /* primal step direction */
    double r[MAX_N];          /* dual step direction */
    double u[MAX_N + 1];      /* multipliers of the active constraints (u[iq]: the one being added) */
    int active[MAX_N + 1];    /* indices of the active constraints */
    int iq;                   /* number of active constraints */
    double R_norm;
} Solver;

/* s_i = n_i^T x - b_i = h_i - G_i x (>= 0 when constraint i holds) */
static double slack(const Solver *s, const double *x, int i) {
    const double *g = s->G + (size_t)i * s->n;
    double v = s->h[i];
    for (int k = 0; k < s->n; k++) v -= g[k] * x[k];
    return v;
}

static int all_finite(int n, const double *x) {
    for (int k = 0; k < n; k++)
        if (!isfinite(x[k])) return 0;
    return 1;
}

/* The round-off below which constraint i counts as met [its units]: the solution of an active constraint sits
   within a few ulps of it, and adding it again would make the active set dependent. */
static double violation(const Solver *s, int i) { return 1e-12 * (1.0 + fabs(s->h[i])); }

/* d = J^T n_i with n_i = -G_i */
static void compute_d(Solver *s, int i) {
    const double *g = s->G + (size_t)i * s->n;
    for (int j = 0; j < s->n; j++) {
        double v = 0.0;
        for (int k = 0; k < s->n; k++) v -= s->J[k][j] * g[k];
        s->d[j] = v;
    }
}

/* z = J2 d2 (the step in the null space of the active normals), r = R^-1 d1 (the multipliers' step) */
static void step_directions(Solver *s) {
    int n = s->n, iq = s->iq;
    for (int i = 0; i < n; i++) {
        double v = 0.0;
        for (int j = iq; j < n; j++) v += s->J[i][j] * s->d[j];
        s->z[i] = v;
    }
    for (int i = iq - 1; i >= 0; i--) {
        double v = s->d[i];
        for (int j = i + 1; j < iq; j++) v -= s->R[i][j] * s->r[j];
        s->r[i] = v / s->R[i][i];
    }
}

/* Givens rotation of (a, b) onto (h, 0): returns cos, sin and writes h; the J update in eiquadprog's form. */
static int givens(double *a, double *b, double *c, double *sn) {
    double h = hypot(*a, *b);
    if (h == 0.0) return 0;
    *c = *a / h;
    *sn = *b / h;
    *b = 0.0;
    if (*c < 0.0) {
        *a = -h;
        *c = -*c;
        *sn = -*sn;
    } else {
        *a = h;
    }
    return 1;
}

/* Append constraint (d = J^T n already computed) to the active set; 0 when it is linearly dependent. */
static int add_constraint(Solver *s) {
    int n = s->n;
    for (int j = n - 1; j >= s->iq + 1; j--) {
        double c, sn;
        if (!givens(&s->d[j - 1], &s->d[j], &c, &sn)) continue;
        double xny = sn / (1.0 + c);
        for (int k = 0; k < n; k++) {
            double t1 = s->J[k][j - 1], t2 = s->J[k][j];
            s->J[k][j - 1] = t1 * c + t2 * sn;
            s->J[k][j] = xny * (t1 + s->J[k][j - 1]) - t2;
        }
    }
    s->iq++;
    for (int i = 0; i < s->iq; i++) s->R[i][s->iq - 1] = s->d[i];
    double pivot = fabs(s->d[s->iq - 1]);
    if (pivot <= DBL_EPSILON * s->R_norm) return 0;
    if (pivot > s->R_norm) s->R_norm = pivot;
    return 1;
}

/* Remove the active constraint at position l (the one being added, at position iq, moves down with the rest). */
static void delete_constraint(Solver *s, int l) {
    int n = s->n;
    for (int i = l; i < s->iq - 1; i++) {
        s->active[i] = s->active[i + 1];
        s->u[i] = s->u[i + 1];
        for (int j = 0; j < n; j++) s->R[j][i] = s->R[j][i + 1];
    }
    s->active[s->iq - 1] = s->active[s->iq];
    s->u[s->iq - 1] = s->u[s->iq];
    s->u[s->iq] = 0.0;
    for (int j = 0; j < s->iq; j++) s->R[j][s->iq - 1] = 0.0;
    s->iq--;
    for (int j = l; j < s->iq; j++) {
        double c, sn;
        if (!givens(&s->R[j][j], &s->R[j + 1][j], &c, &sn)) continue;
        double xny = sn / (1.0 + c);
        for (int k = j + 1; k < s->iq; k++) {
            double t1 = s->R[j][k], t2 = s->R[j + 1][k];
            s->R[j][k] = t1 * c + t2 * sn;
            s->R[j + 1][k] = xny * (t1 + s->R[j][k]) - t2;
        }
        for (int k = 0; k < n; k++) {
            double t1 = s->J[k][j], t2 = s->J[k][j + 1];
            s->J[k][j] = t1 * c + t2 * sn;
            s->J[k][j + 1] = xny * (s->J[k][j] + t1) - t2;
        }
    }
}

/* M = L L^T (k x k, lower triangular L); 0 when M is not positive definite */
static int cholesky(int k, double M[MAX_N][MAX_N], double L[MAX_N][MAX_N]) {
    for (int j = 0; j < k; j++) {
        double v = M[j][j];
        for (int i = 0; i < j; i++) v -= L[j][i] * L[j][i];
        if (!(v > 0.0)) return 0;
        L[j][j] = sqrt(v);
        for (int i = j + 1; i < k; i++) {
            double w = M[i][j];
            for (int q = 0; q < j; q++) w -= L[i][q] * L[j][q];
            L[i][j] = w / L[j][j];
        }
    }
    return 1;
}

/* y = (L L^T)^-1 c */
static void cholesky_solve(int k, double L[MAX_N][MAX_N], const double *c, double *y) {
    double w[MAX_N];
    for (int i = 0; i < k; i++) {
        double v = c[i];
        for (int q = 0; q < i; q++) v -= L[i][q] * w[q];
        w[i] = v / L[i][i];
    }
    for (int i = k - 1; i >= 0; i--) {
        double v = w[i];
        for (int q = i + 1; q < k; q++) v -= L[q][i] * y[q];
        y[i] = v / L[i][i];
    }
}

/* The Hessian H = A^T A + rho I (the cost is 1/2 x^T H x - (A^T b)^T x, halved) and its factor L */
static int hessian(int n, int m, const double *A, double rho, double L[MAX_N][MAX_N]) {
    double H[MAX_N][MAX_N];
    for (int i = 0; i < n; i++) {
        for (int j = 0; j <= i; j++) {
            double v = 0.0;
            for (int k = 0; k < m; k++) v += A[(size_t)k * n + i] * A[(size_t)k * n + j];
            H[i][j] = H[j][i] = v;
        }
        H[i][i] += rho;
    }
    return cholesky(n, H, L);
}

/* The unconstrained minimizer x = (A^T A + rho I)^-1 A^T b, by the smaller of the primal system and the dual one,
   x = A^T (A A^T + rho I)^-1 b (m < n rows); 0 when that system is singular. *factored tells whether L now holds
   the Hessian's factor (the primal system's), which the active set needs. */
static int least_squares(int n, int m, const double *A, const double *b, double rho, double *x, int *factored,
                         double L[MAX_N][MAX_N]) {
    *factored = 0;
    if (m < n) {
        double M[MAX_N][MAX_N], K[MAX_N][MAX_N], w[MAX_N];
        for (int i = 0; i < m; i++) {
            for (int j = 0; j <= i; j++) {
                double v = 0.0;
                for (int k = 0; k < n; k++) v += A[(size_t)i * n + k] * A[(size_t)j * n + k];
                M[i][j] = M[j][i] = v;
            }
            M[i][i] += rho;
        }
        if (!cholesky(m, M, K)) return 0;
        cholesky_solve(m, K, b, w);
        for (int k = 0; k < n; k++) {
            double v = 0.0;
            for (int i = 0; i < m; i++) v += A[(size_t)i * n + k] * w[i];
            x[k] = v;
        }
        return 1;
    }
    double c[MAX_N];
    for (int i = 0; i < n; i++) {
        double v = 0.0;
        for (int k = 0; k < m; k++) v += A[(size_t)k * n + i] * b[k];
        c[i] = v;
    }
    if (!hessian(n, m, A, rho, L)) return 0;
    *factored = 1;
    cholesky_solve(n, L, c, x);
    return 1;
}

enum { NONE_VIOLATED = -1, NAN_SLACK = -2 };

/* The most violated constraint at x (beyond round-off), NONE_VIOLATED, or NAN_SLACK when a slack is NaN */
static int most_violated(const Solver *s, const double *x) {
    int ip = NONE_VIOLATED;
    double worst = 0.0;
    for (int i = 0; i < s->p; i++) {
        double v = slack(s, x, i);
        if (isnan(v)) return NAN_SLACK;
        if (v < worst && v < -violation(s, i)) {
            worst = v;
            ip = i;
        }
    }
    return ip;
}

/* The QP's solution into x, which holds the least squares' (from least_squares, with its factored and L): x
   itself when it satisfies every constraint, else by the dual active set from it. */
static int active_set(int n, int m, const double *A, double rho, int p, const double *G, const double *h, double *x,
                      int factored, double L[MAX_N][MAX_N]) {
    Solver s;
    s.n = n;
    s.p = p;
    s.G = G;
    s.h = h;
    if (!all_finite(n, x)) return NOT_CONVEX;
    int ip = most_violated(&s, x);
    if (ip == NONE_VIOLATED) return SOLVED; /* the least squares satisfies every constraint: the QP's solution */
    if (!factored && !hessian(n, m, A, rho, L)) return NOT_CONVEX;
    /* J = L^-T (upper triangular): solve L^T J = I column by column */
    memset(s.J, 0, sizeof s.J);
    memset(s.R, 0, sizeof s.R);
    for (int col = 0; col < n; col++) {
        for (int i = n - 1; i >= 0; i--) {
            double v = (i == col) ? 1.0 : 0.0;
            for (int k = i + 1; k < n; k++) v -= L[k][i] * s.J[k][col];
            s.J[i][col] = v / L[i][i];
        }
    }
    s.iq = 0;
    s.R_norm = 1.0;
    for (int iteration = 0; iteration < MAX_ITERATIONS; iteration++) {
        /* step 1: the most violated constraint, if any */
        if (iteration > 0) ip = most_violated(&s, x);
        if (ip == NAN_SLACK) return INFEASIBLE;
        if (ip == NONE_VIOLATED) return all_finite(n, x) ? SOLVED : INFEASIBLE;
        s.active[s.iq] = ip;
        s.u[s.iq] = 0.0;
        double sp = slack(&s, x, ip);
        /* step 2: move until ip is active, dropping the active constraints that block */
        for (;;) {
            if (++iteration > MAX_ITERATIONS) return INFEASIBLE;
            compute_d(&s, ip);
            step_directions(&s);
            double t1 = INFINITY, t2 = INFINITY, zn = 0.0;
            int l = -1;
            for (int k = 0; k < s.iq; k++) {
                if (s.r[k] > 0.0 && s.u[k] / s.r[k] < t1) {
                    t1 = s.u[k] / s.r[k];
                    l = k;
                }
            }
            double znorm = 0.0;
            for (int k = 0; k < n; k++) znorm += s.z[k] * s.z[k];
            if (znorm > DBL_EPSILON * DBL_EPSILON) {
                const double *g = G + (size_t)ip * n;
                for (int k = 0; k < n; k++) zn -= s.z[k] * g[k];
                t2 = -sp / zn;
            }
            double t = t1 < t2 ? t1 : t2;
            if (!isfinite(t)) return INFEASIBLE; /* no step: no x satisfies the active set and ip */
            if (!isfinite(t2)) {                 /* step in the multipliers only */
                for (int k = 0; k < s.iq; k++) s.u[k] -= t * s.r[k];
                s.u[s.iq] += t;
                delete_constraint(&s, l);
                continue;
            }
            for (int k = 0; k < n; k++) x[k] += t * s.z[k];
            for (int k = 0; k < s.iq; k++) s.u[k] -= t * s.r[k];
            s.u[s.iq] += t;
            if (t == t2) { /* full step: ip becomes active, with the multiplier u[iq] it has gathered */
                if (!add_constraint(&s)) return INFEASIBLE;
                break;
            }
            delete_constraint(&s, l); /* partial step: l leaves the active set */
            sp = slack(&s, x, ip);
        }
    }
    return INFEASIBLE;
}

static int solve_qp(int n, int m, const double *A, const double *b, double rho, int p, const double *G,
                    const double *h, double *x) {
    double L[MAX_N][MAX_N];
    int factored;
    if (!least_squares(n, m, A, b, rho, x, &factored, L)) return NOT_CONVEX;
    return active_set(n, m, A, rho, p, G, h, x, factored, L);
}

/* Householder QR with column pivoting of T = M^T (n x m), then Q's last n - r columns into out (n x k) */
static int null_space(int m, int n, const double *M, double tolerance, double *out) {
    double T[MAX_N][MAX_P], tau[MAX_N];
    int steps = m < n ? m : n, rank = 0;
    for (int j = 0; j < m; j++)
        for (int i = 0; i < n; i++) T[i][j] = M[(size_t)j * n + i];
    double first = 0.0;
    for (int k = 0; k < steps; k++) {
        int pivot = k; /* the remaining column of largest norm (recomputed: the sizes are tiny, no downdating) */
        double best = -1.0;
        for (int j = k; j < m; j++) {
            double v = 0.0;
            for (int i = k; i < n; i++) v += T[i][j] * T[i][j];
            if (v > best) {
                best = v;
                pivot = j;
            }
        }
        if (pivot != k)
            for (int i = 0; i < n; i++) {
                double t = T[i][k];
                T[i][k] = T[i][pivot];
                T[i][pivot] = t;
            }
        double alpha = sqrt(best);
        if (k == 0) first = alpha;
        if (!(alpha > tolerance * (first > 1.0 ? first : 1.0))) break;
        rank++;
        /* reflector v = x - beta e_k, stored in T[k:, k] with v_k = 1 implied by tau */
        double beta = T[k][k] > 0.0 ? -alpha : alpha;
        double v0 = T[k][k] - beta;
        for (int i = k + 1; i < n; i++) T[i][k] /= v0;
        tau[k] = (beta - T[k][k]) / beta;
        T[k][k] = beta;
        for (int j = k + 1; j < m; j++) { /* apply (I - tau v v^T) to the remaining columns */
            double w = T[k][j];
            for (int i = k + 1; i < n; i++) w += T[i][k] * T[i][j];
            w *= tau[k];
            T[k][j] -= w;
            for (int i = k + 1; i < n; i++) T[i][j] -= w * T[i][k];
        }
    }
    int nullity = n - rank;
    /* Q e_c for c = rank..n-1: apply H_{rank-1} ... H_0 in reverse order to the unit vectors */
    for (int c = 0; c < nullity; c++) {
        double q[MAX_N] = {0.0};
        q[rank + c] = 1.0;
        for (int k = rank - 1; k >= 0; k--) {
            double w = q[k];
            for (int i = k + 1; i < n; i++) w += T[i][k] * q[i];
            w *= tau[k];
            q[k] -= w;
            for (int i = k + 1; i < n; i++) q[i] -= w * T[i][k];
        }
        for (int i = 0; i < n; i++) out[(size_t)i * nullity + c] = q[i];
    }
    return nullity;
}

/* C = A B, A (m x k), B (k x f) row-major */
static void multiply(int m, int k, int f, const double *A, const double *B, double *C) {
    for (int i = 0; i < m; i++)
        for (int j = 0; j < f; j++) {
            double v = 0.0;
            for (int q = 0; q < k; q++) v += A[(size_t)i * k + q] * B[(size_t)q * f + j];
            C[(size_t)i * f + j] = v;
        }
}

static double dot(int n, const double *a, const double *b) {
    double v = 0.0;
    for (int k = 0; k < n; k++) v += a[k] * b[k];
    return v;
}

/* out = Z null(J Z) (n x k); Z NULL: the identity (f = n) */
static int null_within(int m, int n, int f, const double *J, const double *Z, double tolerance, double *out) {
    if (Z == NULL) return null_space(m, n, J, tolerance, out);
    double M[MAX_P * MAX_N], N[MAX_N * MAX_N];
    multiply(m, n, f, J, Z, M);
    int k = null_space(m, f, M, tolerance, N);
    multiply(n, f, k, Z, N, out);
    return k;
}

/* out = base + Z z */
static void lift(int n, int f, const double *base, const double *Z, const double *z, double *out) {
    for (int i = 0; i < n; i++) out[i] = base[i] + dot(f, Z + (size_t)i * f, z);
}

static int solve_level(int n, int f, int m, const double *J, const double *v, const double *base, const double *Z,
                       double rho, int p, const double *G, const double *h, double tolerance, double relax,
                       double *out) {
    double Jr[MAX_P * MAX_N], vr[MAX_P], z[MAX_N], L[MAX_N][MAX_N];
    int factored;
    multiply(m, n, f, J, Z, Jr);
    for (int i = 0; i < m; i++) vr[i] = v[i] - dot(n, J + (size_t)i * n, base);
    if (!least_squares(f, m, Jr, vr, rho, z, &factored, L) || !all_finite(f, z)) return NOT_CONVEX;
    lift(n, f, base, Z, z, out);
    int feasible = 1;
    for (int i = 0; i < p && feasible; i++) feasible = dot(n, G + (size_t)i * n, out) <= h[i] + relax;
    if (feasible) return SOLVED;
    double Gz[MAX_P * MAX_N], hz[MAX_P];
    int q = 0;
    for (int i = 0; i < p; i++) {
        const double *g = G + (size_t)i * n;
        double *row = Gz + (size_t)q * f, largest = 0.0;
        for (int j = 0; j < f; j++) {
            double w = 0.0;
            for (int k = 0; k < n; k++) w += g[k] * Z[(size_t)k * f + j];
            row[j] = w;
            if (fabs(w) > largest) largest = fabs(w);
        }
        if (largest > tolerance) hz[q++] = h[i] - dot(n, g, base) + relax;
    }
    int status = active_set(f, m, Jr, rho, q, Gz, hz, z, factored, L); /* from the least squares' z */
    if (status != SOLVED) return status;
    lift(n, f, base, Z, z, out);
    return SOLVED;
}

/* The rows of joint_box's parameters P, in constraints.py's terms (constraints.box_parameters packs them) */
enum BoxParameter {
    STOP_UPPER, STOP_LOWER,         /* JointLimitsConstraint._stops: [u; -l] where braking must have stopped */
    APPROACH_UPPER, APPROACH_LOWER, /* ._approach: the exponential approach, x gain */
    GAIN,                           /* .gain [1/s], every entry */
    TWICE_DECELERATION,             /* 2 A [rad/s^2] */
    VELOCITY_BOUND,                 /* VelocityLimitsConstraint.bound [rad/s] */
    VELOCITY_JERK,                  /* .jerk [rad/s^3] */
    ACCELERATION_LIMIT,             /* AccelerationLimitsConstraint.limit [rad/s^2] */
    JERK_LIMIT,                     /* JerkLimitsConstraint.limit [rad/s^3] */
    BOX_ROWS
};

/* np.maximum and np.minimum: NaN propagates, and of two equal values (+0 and -0) the second is returned */
static double maximum(double a, double b) { return (a > b || isnan(a)) ? a : b; }
static double minimum(double a, double b) { return (a < b || isnan(a)) ? a : b; }

static void joint_box(int n, const double *q, const double *v, const double *a, double dt, const double *P,
                      double *bounds, double *ceiling) {
    const double *row[BOX_ROWS];
    for (int r = 0; r < BOX_ROWS; r++) row[r] = P + (size_t)r * n;
    for (int j = 0; j < n; j++) {
        double state[2], dynamic[2];
        for (int side = 0; side < 2; side++) { /* side 0: the upper bound u; side 1: -l */
            double sign = side == 0 ? 1.0 : -1.0;
            /* JointLimitsConstraint.ceiling */
            double twice = row[TWICE_DECELERATION][j], a_dt = 0.5 * twice * dt, a_dt_squared = a_dt * a_dt;
            double room = maximum(row[STOP_UPPER + side][j] - sign * q[j], 0.0);
            double braking = sqrt(a_dt_squared + twice * room) - a_dt;
            double approach = maximum(row[APPROACH_UPPER + side][j] - (row[GAIN][j] * sign) * q[j], 0.0);
            double joint_limits = minimum(approach, braking);
            /* VelocityLimitsConstraint.ceiling */
            double bound = row[VELOCITY_BOUND][j], j_dt2 = row[VELOCITY_JERK][j] * dt * dt;
            double signed_velocity = sign * v[j];
            double velocity_room = maximum(bound - signed_velocity, 0.0);
            double step = sqrt(j_dt2 * j_dt2 + 2.0 * j_dt2 * velocity_room) - j_dt2;
            double velocity = minimum(bound, step + signed_velocity);
            /* AccelerationLimitsConstraint.ceiling and JerkLimitsConstraint.ceiling */
            double acceleration = row[ACCELERATION_LIMIT][j] * dt + signed_velocity;
            double jerk = row[JERK_LIMIT][j] * dt * dt + sign * (v[j] + a[j] * dt);
            state[side] = minimum(joint_limits, velocity);
            dynamic[side] = minimum(acceleration, jerk);
        }
        /* the intersection with braking (CompiledStack._box) */
        double lower = -state[1], upper = state[0];
        double high = dynamic[0], low = minimum(-dynamic[1], high);
        double braking = upper < low ? low : high;
        lower = maximum(lower, low);
        upper = minimum(upper, high);
        if (lower > upper) lower = upper = braking;
        bounds[j] = lower;
        bounds[n + j] = upper;
        ceiling[j] = upper;
        ceiling[n + j] = -lower;
    }
}

/* A float64 C-contiguous buffer of ndim dimensions and, for a matrix, `cols` columns (-1: any), or None. */
static int get_matrix(PyObject *obj, Py_buffer *view, int writable, int ndim, Py_ssize_t cols, const char *name) {
    if (obj == Py_None) {
        view->obj = NULL;
        view->buf = NULL;
        view->len = 0;
        return 1;
    }
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) < 0) return 0;
    int ok = view->itemsize == 8 && view->format && strcmp(view->format, "d") == 0 && view->ndim == ndim &&
             (ndim == 1 || cols < 0 || view->shape[1] == cols);
    if (!ok) {
        PyBuffer_Release(view);
        view->obj = NULL;
        PyErr_Format(PyExc_ValueError, "%s: expected a C-contiguous float64 array of %d dimension(s)%s", name, ndim,
                     ndim == 2 ? " with one column per variable" : "");
        return 0;
    }
    return 1;
}

/* A wrapper's argument count; a TypeError naming its signature otherwise */
static int expect_args(Py_ssize_t nargs, Py_ssize_t count, const char *signature) {
    if (nargs == count) return 1;
    PyErr_Format(PyExc_TypeError, "%s takes %zd arguments", signature, count);
    return 0;
}

/* Release the views a wrapper acquired (those left NULL were not) */
static void release(Py_buffer *const *views, size_t count) {
    for (size_t i = 0; i < count; i++)
        if (views[i]->obj) PyBuffer_Release(views[i]);
}

static PyObject *py_solve(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 6, "solve(A, b, rho, G, h, x)")) return NULL;
    Py_buffer vA = {0}, vb = {0}, vG = {0}, vh = {0}, vx = {0};
    Py_buffer *const views[] = {&vA, &vb, &vG, &vh, &vx};
    PyObject *result = NULL;
    double rho = PyFloat_AsDouble(args[2]);
    if (rho == -1.0 && PyErr_Occurred()) return NULL;
    if (!get_matrix(args[5], &vx, 1, 1, 0, "x")) return NULL;
    Py_ssize_t n = vx.obj ? vx.shape[0] : 0;
    if (!vx.obj || n < 1 || n > MAX_N) {
        PyErr_Format(PyExc_ValueError, "x: 1 to %d variables", MAX_N);
        goto done;
    }
    if (!get_matrix(args[0], &vA, 0, 2, n, "A") || !get_matrix(args[1], &vb, 0, 1, 0, "b") ||
        !get_matrix(args[3], &vG, 0, 2, n, "G") || !get_matrix(args[4], &vh, 0, 1, 0, "h"))
        goto done;
    Py_ssize_t m = vA.obj ? vA.shape[0] : 0, p = vG.obj ? vG.shape[0] : 0;
    if ((vb.obj ? vb.shape[0] : 0) != m || (vh.obj ? vh.shape[0] : 0) != p) {
        PyErr_SetString(PyExc_ValueError, "b must have A's rows and h G's rows");
        goto done;
    }
    if (p > MAX_P) {
        PyErr_Format(PyExc_ValueError, "G: at most %d rows", MAX_P);
        goto done;
    }
    int status = solve_qp((int)n, (int)m, vA.buf, vb.buf, rho, (int)p, vG.buf, vh.buf, vx.buf);
    result = PyLong_FromLong(status);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

/* A view's rows (0 for None) */
static Py_ssize_t rows_of(const Py_buffer *view) { return view->obj ? view->shape[0] : 0; }

static PyObject *py_null_within(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 4, "null_within(J, Z, tolerance, out)")) return NULL;
    Py_buffer vJ = {0}, vZ = {0}, vout = {0};
    Py_buffer *const views[] = {&vJ, &vZ, &vout};
    PyObject *result = NULL;
    double tolerance = PyFloat_AsDouble(args[2]);
    if (tolerance == -1.0 && PyErr_Occurred()) return NULL;
    if (!get_matrix(args[0], &vJ, 0, 2, -1, "J")) return NULL;
    if (!vJ.obj) {
        PyErr_SetString(PyExc_ValueError, "J: an array, not None");
        return NULL;
    }
    Py_ssize_t m = vJ.shape[0], n = vJ.shape[1];
    if (n < 1 || n > MAX_N || m > MAX_P) {
        PyErr_Format(PyExc_ValueError, "J: 1 to %d columns and at most %d rows", MAX_N, MAX_P);
        goto done;
    }
    if (!get_matrix(args[1], &vZ, 0, 2, -1, "Z") || !get_matrix(args[3], &vout, 1, 1, 0, "out")) goto done;
    Py_ssize_t f = vZ.obj ? vZ.shape[1] : n;
    if ((vZ.obj && vZ.shape[0] != n) || f < 1 || !vout.obj || vout.shape[0] < n * n) {
        PyErr_SetString(PyExc_ValueError, "Z: n x f with f >= 1, out: at least n x n elements");
        goto done;
    }
    result = PyLong_FromLong(null_within((int)m, (int)n, (int)f, vJ.buf, vZ.buf, tolerance, vout.buf));
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_level(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 10, "level(J, v, base, Z, rho, G, h, tolerance, relax, out)")) return NULL;
    Py_buffer vJ = {0}, vv = {0}, vbase = {0}, vZ = {0}, vG = {0}, vh = {0}, vout = {0};
    Py_buffer *const views[] = {&vJ, &vv, &vbase, &vZ, &vG, &vh, &vout};
    PyObject *result = NULL;
    double rho = PyFloat_AsDouble(args[4]), tolerance = PyFloat_AsDouble(args[7]), relax = PyFloat_AsDouble(args[8]);
    if (PyErr_Occurred()) return NULL;
    if (!get_matrix(args[9], &vout, 1, 1, 0, "out")) return NULL;
    Py_ssize_t n = rows_of(&vout);
    if (n < 1 || n > MAX_N) {
        PyErr_Format(PyExc_ValueError, "out: 1 to %d variables", MAX_N);
        goto done;
    }
    if (!get_matrix(args[0], &vJ, 0, 2, n, "J") || !get_matrix(args[1], &vv, 0, 1, 0, "v") ||
        !get_matrix(args[2], &vbase, 0, 1, 0, "base") || !get_matrix(args[3], &vZ, 0, 2, -1, "Z") ||
        !get_matrix(args[5], &vG, 0, 2, n, "G") || !get_matrix(args[6], &vh, 0, 1, 0, "h"))
        goto done;
    Py_ssize_t m = rows_of(&vJ), p = rows_of(&vG), f = vZ.obj ? vZ.shape[1] : 0;
    if (!vJ.obj || rows_of(&vv) != m || rows_of(&vbase) != n || rows_of(&vZ) != n || f < 1 || rows_of(&vh) != p ||
        m > MAX_P || p > MAX_P) {
        PyErr_SetString(PyExc_ValueError, "level: J (m x n), v (m), base (n), Z (n x f), G (p x n), h (p)");
        goto done;
    }
    int status = solve_level((int)n, (int)f, (int)m, vJ.buf, vv.buf, vbase.buf, vZ.buf, rho, (int)p, vG.buf, vh.buf,
                             tolerance, relax, vout.buf);
    result = PyLong_FromLong(status);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_joint_box(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 7, "joint_box(q, v, a, dt, P, bounds, ceiling)")) return NULL;
    Py_buffer vq = {0}, vv = {0}, va = {0}, vP = {0}, vbounds = {0}, vceiling = {0};
    Py_buffer *const views[] = {&vq, &vv, &va, &vP, &vbounds, &vceiling};
    PyObject *result = NULL;
    double dt = PyFloat_AsDouble(args[3]);
    if (dt == -1.0 && PyErr_Occurred()) return NULL;
    if (!get_matrix(args[0], &vq, 0, 1, 0, "q")) return NULL;
    Py_ssize_t n = rows_of(&vq);
    if (!get_matrix(args[1], &vv, 0, 1, 0, "v") || !get_matrix(args[2], &va, 0, 1, 0, "a") ||
        !get_matrix(args[4], &vP, 0, 2, n, "P") || !get_matrix(args[5], &vbounds, 1, 2, n, "bounds") ||
        !get_matrix(args[6], &vceiling, 1, 1, 0, "ceiling"))
        goto done;
    if (n < 1 || rows_of(&vv) != n || rows_of(&va) != n || rows_of(&vP) != BOX_ROWS || rows_of(&vbounds) != 2 ||
        rows_of(&vceiling) != 2 * n) {
        PyErr_Format(PyExc_ValueError, "joint_box: q, v, a (n), P (%d x n), bounds (2 x n), ceiling (2n)", BOX_ROWS);
        goto done;
    }
    joint_box((int)n, vq.buf, vv.buf, va.buf, dt, vP.buf, vbounds.buf, vceiling.buf);
    result = Py_NewRef(Py_None);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyMethodDef methods[] = {
    {"solve", (PyCFunction)(void (*)(void))py_solve, METH_FASTCALL,
     "solve(A, b, rho, G, h, x) -> status: min ||A x - b||^2 + rho ||x||^2 s.t. G x <= h, into x.\n"
     "A, G: C-contiguous float64 (rows x n) or None; status 0 solved, 1 infeasible, 2 not convex."},
    {"null_within", (PyCFunction)(void (*)(void))py_null_within, METH_FASTCALL,
     "null_within(J, Z, tolerance, out) -> k: Z null(J Z) into out[:n*k] (n x k); Z None: the identity."},
    {"level", (PyCFunction)(void (*)(void))py_level, METH_FASTCALL,
     "level(J, v, base, Z, rho, G, h, tolerance, relax, out) -> status: a lexicographic level in z, qdot into out."},
    {"joint_box", (PyCFunction)(void (*)(void))py_joint_box, METH_FASTCALL,
     "joint_box(q, v, a, dt, P, bounds, ceiling): the stacks' joint box, [l; u] into bounds and [u; -l] into ceiling."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_qp",
    .m_doc = "The control tick's dense QPs: the solver (Goldfarb-Idnani), null spaces, a lexicographic level.",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__qp(void) {
    PyObject *mod = PyModule_Create(&module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "SOLVED", SOLVED) < 0 || PyModule_AddIntConstant(mod, "INFEASIBLE", INFEASIBLE) < 0 ||
        PyModule_AddIntConstant(mod, "NOT_CONVEX", NOT_CONVEX) < 0 || PyModule_AddIntConstant(mod, "MAX_N", MAX_N) < 0 ||
        PyModule_AddStringConstant(mod, "SOURCE_SHA256", SOURCE_SHA256) < 0 ||
        PyModule_AddIntConstant(mod, "BOX_ROWS", BOX_ROWS) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
