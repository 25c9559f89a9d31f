/* isot's compiled kernels (isot_cli._kernels): the control tick's dense QP in one call, and the rest of the tick's
   and the perception frames' plain arithmetic that numpy would spread over many small calls.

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

   closest_points(p1, q1, p2, q2, out1, out2): the closest points of segments [p1, q1] and [p2, q2] (N x 3 each)
   into out1 and out2 (N x 3), by Ericson's algorithm (Real-Time Collision Detection, 5.1.9), degenerate (a point)
   and parallel segments included.

   capsule_pairs(frames, capsules, obstacles, within, out) -> k: the robot capsules' segments in the
   base frame (frames: B x 12, each body's rotation row-major then its position; capsules: C x CAPSULE_COLUMNS,
   body, local start, local end, radius, bounding-sphere radius) against the obstacles' (H x OBSTACLE_COLUMNS: start,
   end, radius, bounding-sphere radius): the pairs whose bounding spheres, and then whose surfaces, are at most
   `within` apart, in row-major (capsule, obstacle) order, into the first k rows of out
   (C*H x PAIR_COLUMNS: capsule, body, obstacle, closest point on the capsule's segment, on the obstacle's, unit
   normal from the first to the second (+z when they meet), surface distance; closest points as closest_points).

   distance_rows(pairs, jacobians, origins, rows): each pair's distance rate row -(n^T J_v + (r x n)^T J_w) into
   rows (k x n), r from its body's origin (origins: B x 3) to its closest point, J its body's Jacobian [v; w]
   (jacobians: 6B x n, body b in rows 6b to 6b + 5).

   damper(rows, distances, q, q0, activation, margin, gain, out_rows, out_bound) -> k: the first-order distance model
   d = d0 + rows (q - q0) of the tracked pairs; those with d <= activation, with the velocity damper's lower bound
   min(-gain (d - margin), 0), into the first k rows of out_rows and out_bound.

   pose_rows(position, quat, J, reference, selected, settings, out_J, out_rate, out_error) -> k: a pose task's
   rows (control.tasks.cartesian.PoseTask, paper Eq. 6): the error [p_d - p; e_o], e_o the vector part of
   q_d (x) q^-1 on the short way round (q the frame's unit quaternion, by MuJoCo's mju_mat2Quat in the caller); the task's k rows of it, of J
   (6 x n) and of the reference twist (selected: 6 flags), on the desired tool axes (the rows of diag(I, R_d^T))
   when in_target_frame; the rate twist_d + gain error with its linear and angular parts capped in norm. reference:
   position_d (3), quat_d (4), rotation_d (9, row-major), twist_d (6); settings: gain, max_speed, max_angular_speed,
   in_target_frame; into out_J (k x n), out_rate and out_error (k).

   pad_contacts(geom, pair_pad, efc_address, dim, efc_force, frame, pos, forces, out): each pad's contacts with the
   grasped body summed (perception.contacts.GraspContacts.measure): contact c (geom pair geom[c], int32) belongs to
   pad pair_pad[geom1, geom2] (int32 ngeom x ngeom, -1 for none); its force in its contact frame (normal, tangent
   1, tangent 2) is `forces` (ncon x 3), or, with forces None (elliptic cones), its constraint rows efc_force[
   efc_address[c] + i] for i < dim[c] (zero beyond, or without rows), as mj_contactForce reads them. Into out
   (pads x PAD_COLUMNS): the normal force, the tangential force in the base frame (frame: ncon x 9, rows normal,
   tangent 1, tangent 2) and the normal-force-weighted sum of the contact positions (pos: ncon x 3). geom,
   efc_address, dim, frame and pos may be strided (data.contact's fields are views into MuJoCo's contact structs).

   depth_cloud(depth, camera, box, focus, out) -> k: the detection's point cloud (perception.detection, stage
   `cloud`): every pixel (u, v) of the depth image (H x W float32 [m]) with 0 < d < max_depth deprojected at its
   centre (paper Eq. 40: x = (u + 0.5 - c_x) d / f_x, y = (v + 0.5 - c_y) d / f_y, z = d), moved to the base frame
   (Eq. 41, P = R P_c + l) and kept inside the box [lower, upper] and, with focus (4: centre, radius), the ball;
   in row-major pixel order into the first k rows of out (H*W x 3). camera (17): f_x, f_y, c_x, c_y, max_depth,
   R (9, row-major), l (3); box (6): lower, upper.

   tactile(depths, xmat, pinv_t, q, radius, side, rest, transform_t, w1, b1, w2, b2, v0, activation, out):
   the tactile perception's estimate of every pad (perception.tactile.TactilePerception.estimate, which documents
   the model) from its marker taxels' depths (P x n): the marker sphere's centre by the precomputed pseudo-inverse,
   the skin's deflection D, the force map's MLP (one hidden layer, ACTIVATION_*) less its output at D = 0, the force in the
   base frame from the pad surface geom's orientation (xmat, P x 9); into out (P x TACTILE_COLUMNS): D, f^s, f^b and
   the tangential part of f^b.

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

/* Distance constraints (constraints.HumanDistanceConstraint, DistanceModel) */
enum { CAPSULE_BODY = 0, CAPSULE_START = 1, CAPSULE_END = 4, CAPSULE_RADIUS = 7, CAPSULE_BOUND = 8, CAPSULE_COLUMNS = 9 };
enum { OBSTACLE_START = 0, OBSTACLE_END = 3, OBSTACLE_RADIUS = 6, OBSTACLE_BOUND = 7, OBSTACLE_COLUMNS = 8 };
enum {
    PAIR_CAPSULE = 0,
    PAIR_BODY = 1,
    PAIR_OBSTACLE = 2,
    PAIR_POINT = 3,
    PAIR_OTHER = 6,
    PAIR_NORMAL = 9,
    PAIR_DISTANCE = 12,
    PAIR_COLUMNS = 13
};

static double clip01(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }

/* Ericson's closest points c1 on [p1, q1] and c2 on [p2, q2], degenerate and parallel segments included */
static void closest_points(const double *p1, const double *q1, const double *p2, const double *q2, double *c1,
                           double *c2) {
    double d1[3], d2[3], r[3];
    for (int i = 0; i < 3; i++) {
        d1[i] = q1[i] - p1[i];
        d2[i] = q2[i] - p2[i];
        r[i] = p1[i] - p2[i];
    }
    double a = dot(3, d1, d1), e = dot(3, d2, d2), f = dot(3, d2, r), c = dot(3, d1, r), b = dot(3, d1, d2);
    int point1 = a <= 1e-12, point2 = e <= 1e-12;
    double safe_a = point1 ? 1.0 : a, safe_e = point2 ? 1.0 : e, denom = a * e - b * b;
    double s = denom > 1e-12 ? clip01((b * f - c * e) / denom) : 0.0, t = (b * s + f) / safe_e;
    if (t < 0.0)
        s = clip01(-c / safe_a);
    else if (t > 1.0)
        s = clip01((b - c) / safe_a);
    t = clip01(t);
    if (point1) {
        s = 0.0;
        t = point2 ? 0.0 : clip01(f / safe_e);
    } else if (point2) {
        s = clip01(-c / safe_a);
        t = 0.0;
    }
    for (int i = 0; i < 3; i++) {
        c1[i] = p1[i] + s * d1[i];
        c2[i] = p2[i] + t * d2[i];
    }
}

static int capsule_pairs(int B, const double *frames, int C, const double *capsules, int H, const double *obstacles,
                         double within, double *out) {
    int k = 0;
    for (int ci = 0; ci < C; ci++) {
        const double *capsule = capsules + (size_t)ci * CAPSULE_COLUMNS;
        int body = (int)capsule[CAPSULE_BODY];
        if (body < 0 || body >= B) return -1;
        const double *R = frames + (size_t)body * 12, *position = R + 9;
        double start[3], end[3], centre[3];
        for (int i = 0; i < 3; i++) {
            start[i] = position[i] + dot(3, R + 3 * i, capsule + CAPSULE_START);
            end[i] = position[i] + dot(3, R + 3 * i, capsule + CAPSULE_END);
            centre[i] = 0.5 * (start[i] + end[i]);
        }
        for (int hi = 0; hi < H; hi++) {
            const double *obstacle = obstacles + (size_t)hi * OBSTACLE_COLUMNS;
            double offset[3];
            for (int i = 0; i < 3; i++)
                offset[i] = 0.5 * (obstacle[OBSTACLE_START + i] + obstacle[OBSTACLE_END + i]) - centre[i];
            if (!(sqrt(dot(3, offset, offset)) - capsule[CAPSULE_BOUND] - obstacle[OBSTACLE_BOUND] <= within)) continue;
            double *pair = out + (size_t)k * PAIR_COLUMNS, *point = pair + PAIR_POINT, *other = pair + PAIR_OTHER;
            closest_points(start, end, obstacle + OBSTACLE_START, obstacle + OBSTACLE_END, point, other);
            double direction[3] = {other[0] - point[0], other[1] - point[1], other[2] - point[2]};
            double norm = sqrt(dot(3, direction, direction));
            double distance = norm - capsule[CAPSULE_RADIUS] - obstacle[OBSTACLE_RADIUS];
            if (!(distance <= within)) continue;
            for (int i = 0; i < 3; i++) pair[PAIR_NORMAL + i] = norm > 1e-9 ? direction[i] / norm : (i == 2);
            pair[PAIR_CAPSULE] = ci;
            pair[PAIR_BODY] = body;
            pair[PAIR_OBSTACLE] = hi;
            pair[PAIR_DISTANCE] = distance;
            k++;
        }
    }
    return k;
}

static int distance_rows(int k, int n, const double *pairs, int B, const double *jacobians, const double *origins,
                         double *rows) {
    for (int p = 0; p < k; p++) {
        const double *pair = pairs + (size_t)p * PAIR_COLUMNS, *normal = pair + PAIR_NORMAL;
        int body = (int)pair[PAIR_BODY];
        if (body < 0 || body >= B) return 0;
        const double *origin = origins + 3 * body, *J = jacobians + (size_t)6 * body * n;
        double r[3] = {pair[PAIR_POINT] - origin[0], pair[PAIR_POINT + 1] - origin[1], pair[PAIR_POINT + 2] - origin[2]};
        double arm[3] = {r[1] * normal[2] - r[2] * normal[1], r[2] * normal[0] - r[0] * normal[2],
                         r[0] * normal[1] - r[1] * normal[0]};
        for (int j = 0; j < n; j++) {
            double rate = 0.0;
            for (int i = 0; i < 3; i++) rate += normal[i] * J[i * n + j] + arm[i] * J[(3 + i) * n + j];
            rows[(size_t)p * n + j] = -rate;
        }
    }
    return 1;
}

static int damper(int k, int n, const double *rows, const double *distances, const double *q, const double *q0,
                  double activation, double margin, double gain, double *out_rows, double *out_bound) {
    double dq[MAX_N];
    for (int j = 0; j < n; j++) dq[j] = q[j] - q0[j];
    int active = 0;
    for (int p = 0; p < k; p++) {
        const double *row = rows + (size_t)p * n;
        double distance = distances[p] + dot(n, row, dq);
        if (!(distance <= activation)) continue;
        memcpy(out_rows + (size_t)active * n, row, sizeof(double) * n);
        out_bound[active++] = minimum(-gain * (distance - margin), 0.0);
    }
    return active;
}

/* Pose tasks (control.tasks.cartesian) */
enum { REFERENCE_POSITION = 0, REFERENCE_QUAT = 3, REFERENCE_ROTATION = 7, REFERENCE_TWIST = 16, REFERENCE_COLUMNS = 22 };
enum { SETTING_GAIN = 0, SETTING_SPEED = 1, SETTING_ANGULAR_SPEED = 2, SETTING_TARGET_FRAME = 3, SETTINGS = 4 };
/* The vector part of a (x) b^-1 for unit quaternions, on the short way round (its scalar part >= 0) */
static void quaternion_error(const double *a, const double *b, double *e) {
    double w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    double v[3] = {-a[0] * b[1] + a[1] * b[0] - a[2] * b[3] + a[3] * b[2],
                   -a[0] * b[2] + a[1] * b[3] + a[2] * b[0] - a[3] * b[1],
                   -a[0] * b[3] - a[1] * b[2] + a[2] * b[1] + a[3] * b[0]};
    for (int i = 0; i < 3; i++) e[i] = w >= 0.0 ? v[i] : -v[i];
}

static void cap_norm(int k, double *v, double limit) {
    double norm = sqrt(dot(k, v, v));
    if (norm > limit)
        for (int i = 0; i < k; i++) v[i] *= limit / norm;
}

static int pose_rows(int n, const double *position, const double *quat, const double *J, const double *reference,
                     const double *selected, const double *settings, double *out_J, double *out_rate, double *out_error) {
    double full[6], axes[6][6] = {{0.0}};
    const double *twist = reference + REFERENCE_TWIST, *rotation_d = reference + REFERENCE_ROTATION;
    for (int i = 0; i < 3; i++) full[i] = reference[REFERENCE_POSITION + i] - position[i];
    quaternion_error(reference + REFERENCE_QUAT, quat, full + 3);
    for (int i = 0; i < 3; i++) {
        axes[i][i] = 1.0;
        for (int j = 0; j < 3; j++) axes[3 + i][3 + j] = rotation_d[3 * j + i]; /* the desired tool axes, R_d^T */
    }
    int k = 0, linear = 0, target_frame = settings[SETTING_TARGET_FRAME] != 0.0;
    for (int r = 0; r < 6; r++) {
        if (selected[r] == 0.0) continue;
        double error = full[r], rate = twist[r], *row = out_J + (size_t)k * n;
        if (target_frame) { /* row r of diag(I, R_d^T) times the error, the twist and J */
            const double *axis = axes[r];
            error = rate = 0.0;
            for (int i = 0; i < 6; i++) {
                error += axis[i] * full[i];
                rate += axis[i] * twist[i];
            }
            for (int j = 0; j < n; j++) {
                double value = 0.0;
                for (int i = 0; i < 6; i++) value += axis[i] * J[i * n + j];
                row[j] = value;
            }
        } else
            memcpy(row, J + (size_t)r * n, sizeof(double) * n);
        out_error[k] = error;
        out_rate[k] = rate + settings[SETTING_GAIN] * error; /* the reference's feed-forward plus feedback */
        linear += r < 3;
        k++;
    }
    cap_norm(linear, out_rate, settings[SETTING_SPEED]);
    cap_norm(k - linear, out_rate + linear, settings[SETTING_ANGULAR_SPEED]);
    return k;
}

/* Element (i, j) of a strided view */
static const void *element(const Py_buffer *view, Py_ssize_t i, Py_ssize_t j) {
    return (const char *)view->buf + i * view->strides[0] + (view->ndim > 1 ? j * view->strides[1] : 0);
}
#define INT_AT(view, i, j) (*(const int *)element(view, i, j))
#define DOUBLE_AT(view, i, j) (*(const double *)element(view, i, j))

/* Grasp contacts (perception.contacts) */
enum { PAD_NORMAL = 0, PAD_TANGENTIAL = 1, PAD_WEIGHTED = 4, PAD_COLUMNS = 7 };

static void pad_contacts(const Py_buffer *geom, const Py_buffer *pair_pad, int ngeom, const Py_buffer *efc_address,
                         const Py_buffer *dim, int nefc, const double *efc_force, const Py_buffer *frame,
                         const Py_buffer *pos, const double *forces, int pads, double *out) {
    memset(out, 0, sizeof(double) * (size_t)pads * PAD_COLUMNS);
    for (Py_ssize_t c = 0; c < geom->shape[0]; c++) {
        int a = INT_AT(geom, c, 0), b = INT_AT(geom, c, 1);
        if (a < 0 || b < 0 || a >= ngeom || b >= ngeom) continue;
        int pad = INT_AT(pair_pad, a, b);
        if (pad < 0 || pad >= pads) continue;
        double f[3] = {0.0, 0.0, 0.0};
        int address = forces ? -1 : INT_AT(efc_address, c, 0), rows = forces ? 0 : INT_AT(dim, c, 0);
        for (int i = 0; i < 3; i++)
            if (forces)
                f[i] = forces[3 * c + i];
            else if (address >= 0 && i < rows && address + i < nefc)
                f[i] = efc_force[address + i];
        double *row = out + PAD_COLUMNS * pad;
        row[PAD_NORMAL] += f[0];
        for (int i = 0; i < 3; i++) {
            row[PAD_TANGENTIAL + i] += f[1] * DOUBLE_AT(frame, c, 3 + i) + f[2] * DOUBLE_AT(frame, c, 6 + i);
            row[PAD_WEIGHTED + i] += f[0] * DOUBLE_AT(pos, c, i);
        }
    }
}

/* Depth image to point cloud (perception.detection) */
enum { CAMERA_FX = 0, CAMERA_FY, CAMERA_CX, CAMERA_CY, CAMERA_MAX_DEPTH, CAMERA_ROTATION, CAMERA_TRANSLATION = 14,
       CAMERA_COLUMNS = 17 };

static int depth_cloud(int height, int width, const float *depth, const double *camera, const double *box,
                       const double *focus, double *out) {
    const double *R = camera + CAMERA_ROTATION, *l = camera + CAMERA_TRANSLATION;
    double squared_radius = focus ? focus[3] * focus[3] : 0.0;
    int k = 0;
    for (int v = 0; v < height; v++)
        for (int u = 0; u < width; u++) {
            float pixel = depth[(size_t)v * width + u];
            if (!(pixel > 0.0f && pixel < (float)camera[CAMERA_MAX_DEPTH])) continue; /* compared in float32 */
            double d = pixel;
            double optical[3] = {(u + 0.5 - camera[CAMERA_CX]) * d / camera[CAMERA_FX],
                                 (v + 0.5 - camera[CAMERA_CY]) * d / camera[CAMERA_FY], d};
            double *p = out + 3 * (size_t)k;
            int inside = 1;
            for (int i = 0; i < 3; i++) {
                p[i] = R[3 * i] * optical[0] + R[3 * i + 1] * optical[1] + R[3 * i + 2] * optical[2] + l[i];
                inside &= p[i] >= box[i] && p[i] <= box[3 + i];
            }
            if (inside && focus) {
                double offset[3] = {p[0] - focus[0], p[1] - focus[1], p[2] - focus[2]};
                inside = dot(3, offset, offset) <= squared_radius;
            }
            k += inside;
        }
    return k;
}

/* Tactile estimate (perception.tactile) */
enum { ACTIVATION_IDENTITY = 0, ACTIVATION_RELU = 1, ACTIVATION_TANH = 2, ACTIVATION_LOGISTIC = 3 };
enum { TACTILE_DEFORMATION = 0, TACTILE_SENSOR = 3, TACTILE_BASE = 6, TACTILE_TANGENTIAL = 9, TACTILE_COLUMNS = 12 };
#define MAX_HIDDEN 64

typedef struct {
    int n, hidden, activation;
    const double *pinv_t, *q, *w1, *b1, *w2, *b2;
    double v0;
} ForceModel;

/* The MLP f = act(x W1 + b1) W2 + b2 of the features x (3) into f (3) */
static void force_map(const ForceModel *m, const double *x, double *f) {
    double h[MAX_HIDDEN];
    for (int u = 0; u < m->hidden; u++) {
        double a = x[0] * m->w1[u] + x[1] * m->w1[m->hidden + u] + x[2] * m->w1[2 * m->hidden + u] + m->b1[u];
        h[u] = m->activation == ACTIVATION_RELU      ? maximum(a, 0.0)
               : m->activation == ACTIVATION_TANH     ? tanh(a)
               : m->activation == ACTIVATION_LOGISTIC ? 1.0 / (1.0 + exp(-a))
                                                      : a;
    }
    for (int i = 0; i < 3; i++) {
        double sum = 0.0;
        for (int u = 0; u < m->hidden; u++) sum += h[u] * m->w2[3 * u + i];
        f[i] = sum + m->b2[i];
    }
}

static void tactile_pad(const ForceModel *m, const double *depths, const double *xmat, double radius, double side,
                        const double *rest, const double *transform_t, double *out) {
    double sol[3] = {0.0, 0.0, 0.0}, deepest = -INFINITY;
    for (int k = 0; k < m->n; k++) {
        double r = radius - depths[k], value = r * r - m->q[k];
        for (int j = 0; j < 3; j++) sol[j] += value * m->pinv_t[3 * k + j];
        deepest = maximum(deepest, depths[k]);
    }
    double w = sol[2] - sol[0] * sol[0] - sol[1] * sol[1];
    double delta[3] = {m->v0 - side * sqrt(maximum(w, 0.0)) - rest[0], sol[0] - rest[1], sol[1] - rest[2]};
    double *D = out + TACTILE_DEFORMATION, *fs = out + TACTILE_SENSOR, *fb = out + TACTILE_BASE;
    double touching = deepest > 0.0;
    for (int i = 0; i < 3; i++)
        D[i] = (delta[0] * transform_t[i] + delta[1] * transform_t[3 + i] + delta[2] * transform_t[6 + i]) * touching;
    double features[3] = {fabs(D[0]), fabs(D[1]), D[2]}, rest_features[3] = {0.0, 0.0, 0.0}, tare[3];
    force_map(m, features, fs);
    force_map(m, rest_features, tare); /* the map's output for an undeformed skin */
    for (int i = 0; i < 3; i++) fs[i] -= tare[i];
    fs[0] = copysign(fs[0], D[0]); /* shear magnitudes, signed by the deflection */
    fs[1] = copysign(fs[1], D[1]);
    fs[2] = maximum(fs[2], 0.0);
    double g[3] = {fs[2], fs[0], fs[1]}; /* f^s on the geom's axes: x_s = geom y, y_s = geom z, z_s = geom x */
    for (int i = 0; i < 3; i++) {
        fb[i] = xmat[3 * i] * g[0] + xmat[3 * i + 1] * g[1] + xmat[3 * i + 2] * g[2];
        out[TACTILE_TANGENTIAL + i] = fb[i] - xmat[3 * i] * fs[2]; /* less the normal part, f_z along geom x */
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

/* A strided buffer of `format` ("i": int32, "d": float64) with ndim dimensions and, for a matrix, `cols`
   columns (a view into MuJoCo's contact structs), or None */
static int get_strided(PyObject *obj, Py_buffer *view, const char *format, int ndim, Py_ssize_t cols, const char *name) {
    if (obj == Py_None) {
        view->obj = NULL;
        return 1;
    }
    if (PyObject_GetBuffer(obj, view, PyBUF_STRIDES | PyBUF_FORMAT) < 0) return 0;
    const char *f = view->format ? view->format : "";
    if (*f == '=' || *f == '<' || *f == '@') f++;
    int ok = strcmp(f, format) == 0 && view->itemsize == (*format == 'i' ? 4 : 8) && view->ndim == ndim &&
             (ndim == 1 || cols < 0 || view->shape[1] == cols);
    if (!ok) {
        PyBuffer_Release(view);
        view->obj = NULL;
        PyErr_Format(PyExc_ValueError, "%s: expected a %s array of %d dimension(s)", name,
                     *format == 'i' ? "int32" : "float64", ndim);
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

static PyObject *py_closest_points(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 6, "closest_points(p1, q1, p2, q2, out1, out2)")) return NULL;
    Py_buffer v[6] = {{0}};
    Py_buffer *const views[] = {&v[0], &v[1], &v[2], &v[3], &v[4], &v[5]};
    static const char *const names[] = {"p1", "q1", "p2", "q2", "out1", "out2"};
    PyObject *result = NULL;
    for (int i = 0; i < 6; i++)
        if (!get_matrix(args[i], &v[i], i >= 4, 2, 3, names[i])) goto done;
    Py_ssize_t N = rows_of(&v[0]);
    for (int i = 0; i < 6; i++)
        if (!v[i].obj || rows_of(&v[i]) != N) {
            PyErr_SetString(PyExc_ValueError, "closest_points: six N x 3 arrays");
            goto done;
        }
    for (Py_ssize_t p = 0; p < N; p++) {
        const double *p1 = (const double *)v[0].buf + 3 * p, *q1 = (const double *)v[1].buf + 3 * p;
        const double *p2 = (const double *)v[2].buf + 3 * p, *q2 = (const double *)v[3].buf + 3 * p;
        closest_points(p1, q1, p2, q2, (double *)v[4].buf + 3 * p, (double *)v[5].buf + 3 * p);
    }
    result = Py_NewRef(Py_None);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_capsule_pairs(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 5, "capsule_pairs(frames, capsules, obstacles, within, out)")) return NULL;
    Py_buffer vframes = {0}, vcapsules = {0}, vobstacles = {0}, vout = {0};
    Py_buffer *const views[] = {&vframes, &vcapsules, &vobstacles, &vout};
    PyObject *result = NULL;
    double within = PyFloat_AsDouble(args[3]);
    if (within == -1.0 && PyErr_Occurred()) return NULL;
    if (!get_matrix(args[0], &vframes, 0, 2, 12, "frames") ||
        !get_matrix(args[1], &vcapsules, 0, 2, CAPSULE_COLUMNS, "capsules") ||
        !get_matrix(args[2], &vobstacles, 0, 2, OBSTACLE_COLUMNS, "obstacles") ||
        !get_matrix(args[4], &vout, 1, 2, PAIR_COLUMNS, "out"))
        goto done;
    Py_ssize_t B = rows_of(&vframes), C = rows_of(&vcapsules), H = rows_of(&vobstacles);
    if (!vframes.obj || !vcapsules.obj || !vobstacles.obj || rows_of(&vout) < C * H) {
        PyErr_SetString(PyExc_ValueError, "capsule_pairs: frames (B x 12), capsules (C x 9), obstacles (H x 8), "
                                          "out (at least C*H x 13)");
        goto done;
    }
    int k = capsule_pairs((int)B, vframes.buf, (int)C, vcapsules.buf, (int)H, vobstacles.buf, within, vout.buf);
    if (k < 0)
        PyErr_SetString(PyExc_ValueError, "capsules: a body index outside frames");
    else
        result = PyLong_FromLong(k);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_distance_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 4, "distance_rows(pairs, jacobians, origins, rows)")) return NULL;
    Py_buffer vpairs = {0}, vjacobians = {0}, vorigins = {0}, vrows = {0};
    Py_buffer *const views[] = {&vpairs, &vjacobians, &vorigins, &vrows};
    PyObject *result = NULL;
    if (!get_matrix(args[0], &vpairs, 0, 2, PAIR_COLUMNS, "pairs") ||
        !get_matrix(args[1], &vjacobians, 0, 2, -1, "jacobians") || !get_matrix(args[2], &vorigins, 0, 2, 3, "origins") ||
        !get_matrix(args[3], &vrows, 1, 2, -1, "rows"))
        goto done;
    Py_ssize_t k = rows_of(&vpairs), B = rows_of(&vorigins), n = vrows.obj ? vrows.shape[1] : 0;
    if (!vjacobians.obj || !vrows.obj || n < 1 || vjacobians.shape[1] != n || rows_of(&vjacobians) != 6 * B ||
        rows_of(&vrows) != k) {
        PyErr_SetString(PyExc_ValueError, "distance_rows: pairs (k x 13), jacobians (6B x n), origins (B x 3), rows (k x n)");
        goto done;
    }
    if (!distance_rows((int)k, (int)n, vpairs.buf, (int)B, vjacobians.buf, vorigins.buf, vrows.buf))
        PyErr_SetString(PyExc_ValueError, "pairs: a body index outside origins");
    else
        result = Py_NewRef(Py_None);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_damper(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 9, "damper(rows, distances, q, q0, activation, margin, gain, out_rows, out_bound)"))
        return NULL;
    Py_buffer vrows = {0}, vdistances = {0}, vq = {0}, vq0 = {0}, vout_rows = {0}, vout_bound = {0};
    Py_buffer *const views[] = {&vrows, &vdistances, &vq, &vq0, &vout_rows, &vout_bound};
    PyObject *result = NULL;
    double activation = PyFloat_AsDouble(args[4]), margin = PyFloat_AsDouble(args[5]), gain = PyFloat_AsDouble(args[6]);
    if (PyErr_Occurred()) return NULL;
    if (!get_matrix(args[2], &vq, 0, 1, 0, "q")) return NULL;
    Py_ssize_t n = rows_of(&vq);
    if (!get_matrix(args[0], &vrows, 0, 2, n, "rows") || !get_matrix(args[1], &vdistances, 0, 1, 0, "distances") ||
        !get_matrix(args[3], &vq0, 0, 1, 0, "q0") || !get_matrix(args[7], &vout_rows, 1, 2, n, "out_rows") ||
        !get_matrix(args[8], &vout_bound, 1, 1, 0, "out_bound"))
        goto done;
    Py_ssize_t k = rows_of(&vrows);
    if (n < 1 || n > MAX_N || rows_of(&vdistances) != k || rows_of(&vq0) != n || rows_of(&vout_rows) < k ||
        rows_of(&vout_bound) < k) {
        PyErr_Format(PyExc_ValueError, "damper: rows (k x n), distances (k), q and q0 (n <= %d), out_rows (k x n), "
                     "out_bound (k)", MAX_N);
        goto done;
    }
    result = PyLong_FromLong(damper((int)k, (int)n, vrows.buf, vdistances.buf, vq.buf, vq0.buf, activation, margin,
                                    gain, vout_rows.buf, vout_bound.buf));
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_pose_rows(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 9, "pose_rows(position, quat, J, reference, selected, settings, out_J, out_rate, "
                               "out_error)"))
        return NULL;
    Py_buffer v[9] = {{0}};
    Py_buffer *views[9];
    for (int i = 0; i < 9; i++) views[i] = &v[i];
    static const int dimensions[9] = {1, 1, 2, 1, 1, 1, 2, 1, 1};
    static const char *const names[9] = {"position", "quat", "J", "reference", "selected", "settings", "out_J",
                                         "out_rate", "out_error"};
    PyObject *result = NULL;
    for (int i = 0; i < 9; i++)
        if (!get_matrix(args[i], &v[i], i >= 6, dimensions[i], -1, names[i]) || !v[i].obj) {
            if (!PyErr_Occurred()) PyErr_Format(PyExc_ValueError, "%s: an array, not None", names[i]);
            goto done;
        }
    Py_ssize_t n = v[2].shape[1], k = 0;
    for (Py_ssize_t r = 0; r < rows_of(&v[4]); r++) k += ((const double *)v[4].buf)[r] != 0.0;
    if (rows_of(&v[0]) != 3 || rows_of(&v[1]) != 4 || rows_of(&v[2]) != 6 ||
        rows_of(&v[3]) != REFERENCE_COLUMNS || rows_of(&v[4]) != 6 || rows_of(&v[5]) != SETTINGS ||
        rows_of(&v[6]) != k || v[6].shape[1] != n || rows_of(&v[7]) != k || rows_of(&v[8]) != k) {
        PyErr_Format(PyExc_ValueError, "pose_rows: position (3), quat (4), J (6 x n), reference (%d), "
                     "selected (6 flags, k set), settings (%d), out_J (k x n), out_rate and out_error (k)",
                     REFERENCE_COLUMNS, SETTINGS);
        goto done;
    }
    result = PyLong_FromLong(pose_rows((int)n, v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, v[6].buf,
                                       v[7].buf, v[8].buf));
done:
    release(views, 9);
    return result;
}

static PyObject *py_pad_contacts(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 9, "pad_contacts(geom, pair_pad, efc_address, dim, efc_force, frame, pos, forces, out)"))
        return NULL;
    Py_buffer vgeom = {0}, vpair = {0}, vaddress = {0}, vdim = {0}, vefc = {0}, vframe = {0}, vpos = {0}, vforces = {0},
              vout = {0};
    Py_buffer *const views[] = {&vgeom, &vpair, &vaddress, &vdim, &vefc, &vframe, &vpos, &vforces, &vout};
    PyObject *result = NULL;
    if (!get_strided(args[0], &vgeom, "i", 2, 2, "geom") || !get_strided(args[1], &vpair, "i", 2, -1, "pair_pad") ||
        !get_strided(args[2], &vaddress, "i", 1, 0, "efc_address") || !get_strided(args[3], &vdim, "i", 1, 0, "dim") ||
        !get_matrix(args[4], &vefc, 0, 1, 0, "efc_force") || !get_strided(args[5], &vframe, "d", 2, 9, "frame") ||
        !get_strided(args[6], &vpos, "d", 2, 3, "pos") || !get_matrix(args[7], &vforces, 0, 2, 3, "forces") ||
        !get_matrix(args[8], &vout, 1, 2, PAD_COLUMNS, "out"))
        goto done;
    Py_ssize_t ncon = vgeom.obj ? vgeom.shape[0] : 0, ngeom = vpair.obj ? vpair.shape[0] : 0;
    if (!vgeom.obj || !vpair.obj || vpair.shape[1] != ngeom || !vframe.obj || vframe.shape[0] != ncon || !vpos.obj ||
        vpos.shape[0] != ncon || !vout.obj ||
        (vforces.obj ? rows_of(&vforces) != ncon
                     : (!vaddress.obj || !vdim.obj || !vefc.obj || vaddress.shape[0] != ncon || vdim.shape[0] != ncon))) {
        PyErr_SetString(PyExc_ValueError, "pad_contacts: geom (ncon x 2), pair_pad (ngeom x ngeom), frame (ncon x 9), "
                                          "pos (ncon x 3), forces (ncon x 3) or efc_address, dim (ncon) and efc_force");
        goto done;
    }
    pad_contacts(&vgeom, &vpair, (int)ngeom, &vaddress, &vdim, (int)rows_of(&vefc), vefc.buf, &vframe, &vpos,
                 vforces.buf, (int)rows_of(&vout), vout.buf);
    result = Py_NewRef(Py_None);
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_depth_cloud(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 5, "depth_cloud(depth, camera, box, focus, out)")) return NULL;
    Py_buffer vdepth = {0}, vcamera = {0}, vbox = {0}, vfocus = {0}, vout = {0};
    Py_buffer *const views[] = {&vdepth, &vcamera, &vbox, &vfocus, &vout};
    PyObject *result = NULL;
    if (PyObject_GetBuffer(args[0], &vdepth, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return NULL;
    if (vdepth.itemsize != 4 || !vdepth.format || strcmp(vdepth.format, "f") != 0 || vdepth.ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "depth: expected a C-contiguous float32 image (H x W)");
        goto done;
    }
    if (!get_matrix(args[1], &vcamera, 0, 1, 0, "camera") || !get_matrix(args[2], &vbox, 0, 1, 0, "box") ||
        !get_matrix(args[3], &vfocus, 0, 1, 0, "focus") || !get_matrix(args[4], &vout, 1, 2, 3, "out"))
        goto done;
    Py_ssize_t height = vdepth.shape[0], width = vdepth.shape[1];
    if (rows_of(&vcamera) != CAMERA_COLUMNS || rows_of(&vbox) != 6 || (vfocus.obj && rows_of(&vfocus) != 4) ||
        rows_of(&vout) < height * width) {
        PyErr_Format(PyExc_ValueError, "depth_cloud: camera (%d), box (6), focus (4) or None, out (H*W x 3)",
                     CAMERA_COLUMNS);
        goto done;
    }
    result = PyLong_FromLong(depth_cloud((int)height, (int)width, vdepth.buf, vcamera.buf, vbox.buf, vfocus.buf,
                                         vout.buf));
done:
    release(views, sizeof views / sizeof *views);
    return result;
}

static PyObject *py_tactile(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (!expect_args(nargs, 15,
                     "tactile(depths, xmat, pinv_t, q, radius, side, rest, transform_t, w1, b1, w2, b2, v0, activation, "
                     "out)"))
        return NULL;
    enum { DEPTHS, XMAT, PINV_T, Q, RADIUS, SIDE, REST, TRANSFORM_T, W1, B1, W2, B2, OUT, ARRAYS };
    static const int argument[ARRAYS] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 14};
    static const int dimensions[ARRAYS] = {2, 2, 2, 1, 1, 1, 2, 2, 2, 1, 2, 1, 2};
    static const char *const names[ARRAYS] = {"depths", "xmat",  "pinv_t", "q",  "radius", "side", "rest",
                                              "transform_t", "w1", "b1", "w2", "b2", "out"};
    Py_buffer v[ARRAYS] = {{0}};
    Py_buffer *views[ARRAYS];
    for (int i = 0; i < ARRAYS; i++) views[i] = &v[i];
    PyObject *result = NULL;
    double v0 = PyFloat_AsDouble(args[12]);
    long activation = PyLong_AsLong(args[13]);
    if (PyErr_Occurred()) return NULL;
    for (int i = 0; i < ARRAYS; i++)
        if (!get_matrix(args[argument[i]], &v[i], i == OUT, dimensions[i], -1, names[i])) goto done;
    for (int i = 0; i < ARRAYS; i++)
        if (!v[i].obj) {
            PyErr_Format(PyExc_ValueError, "%s: an array, not None", names[i]);
            goto done;
        }
    Py_ssize_t P = rows_of(&v[DEPTHS]), n = v[DEPTHS].shape[1], H = rows_of(&v[B1]);
    int ok = rows_of(&v[XMAT]) == P && v[XMAT].shape[1] == 9 && rows_of(&v[PINV_T]) == n && v[PINV_T].shape[1] == 3 &&
             rows_of(&v[Q]) == n && rows_of(&v[RADIUS]) == P && rows_of(&v[SIDE]) == P && rows_of(&v[REST]) == P &&
             v[REST].shape[1] == 3 && rows_of(&v[TRANSFORM_T]) == P && v[TRANSFORM_T].shape[1] == 9 &&
             rows_of(&v[W1]) == 3 && v[W1].shape[1] == H && rows_of(&v[W2]) == H && v[W2].shape[1] == 3 &&
             rows_of(&v[B2]) == 3 && rows_of(&v[OUT]) == P &&
             v[OUT].shape[1] == TACTILE_COLUMNS && H >= 1 && H <= MAX_HIDDEN && activation >= ACTIVATION_IDENTITY &&
             activation <= ACTIVATION_LOGISTIC;
    if (!ok) {
        PyErr_Format(PyExc_ValueError, "tactile: depths (P x n), xmat (P x 9), pinv_t (n x 3), q (n), radius, side "
                     "(P), rest (P x 3), transform_t (P x 9), w1 (3 x H), b1 (H <= %d), w2 (H x 3), b2 (3), "
                     "an ACTIVATION_* code, out (P x %d)", MAX_HIDDEN, TACTILE_COLUMNS);
        goto done;
    }
    ForceModel model = {(int)n, (int)H, (int)activation, v[PINV_T].buf, v[Q].buf, v[W1].buf, v[B1].buf,
                        v[W2].buf, v[B2].buf, v0};
    for (Py_ssize_t p = 0; p < P; p++)
        tactile_pad(&model, (const double *)v[DEPTHS].buf + p * n, (const double *)v[XMAT].buf + 9 * p,
                    ((const double *)v[RADIUS].buf)[p], ((const double *)v[SIDE].buf)[p],
                    (const double *)v[REST].buf + 3 * p, (const double *)v[TRANSFORM_T].buf + 9 * p,
                    (double *)v[OUT].buf + TACTILE_COLUMNS * p);
    result = Py_NewRef(Py_None);
done:
    release(views, ARRAYS);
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
    {"closest_points", (PyCFunction)(void (*)(void))py_closest_points, METH_FASTCALL,
     "closest_points(p1, q1, p2, q2, out1, out2): the closest points of segments [p1, q1], [p2, q2] (N x 3 each)."},
    {"capsule_pairs", (PyCFunction)(void (*)(void))py_capsule_pairs, METH_FASTCALL,
     "capsule_pairs(frames, capsules, obstacles, within, out) -> k: robot capsule / obstacle pairs."},
    {"distance_rows", (PyCFunction)(void (*)(void))py_distance_rows, METH_FASTCALL,
     "distance_rows(pairs, jacobians, origins, rows): the pairs' distance rate rows into rows (k x n)."},
    {"damper", (PyCFunction)(void (*)(void))py_damper, METH_FASTCALL,
     "damper(rows, distances, q, q0, activation, margin, gain, out_rows, out_bound) -> k: the active dampers."},
    {"pose_rows", (PyCFunction)(void (*)(void))py_pose_rows, METH_FASTCALL,
     "pose_rows(position, quat, J, reference, selected, settings, out_J, out_rate, out_error) -> k: a pose "
     "task's rows."},
    {"pad_contacts", (PyCFunction)(void (*)(void))py_pad_contacts, METH_FASTCALL,
     "pad_contacts(geom, pair_pad, efc_address, dim, efc_force, frame, pos, forces, out): each pad's contacts summed "
     "into out (pads x 7)."},
    {"depth_cloud", (PyCFunction)(void (*)(void))py_depth_cloud, METH_FASTCALL,
     "depth_cloud(depth, camera, box, focus, out) -> k: a depth image's points in the base frame, cropped, into out."},
    {"tactile", (PyCFunction)(void (*)(void))py_tactile, METH_FASTCALL,
     "tactile(depths, xmat, pinv_t, q, radius, side, rest, transform_t, w1, b1, w2, b2, v0, activation, out): "
     "every pad's D, f^s, f^b and tangential f^b into out (P x 12)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT,
    .m_name = "_kernels",
    .m_doc = "isot's compiled kernels: the QP solver (Goldfarb-Idnani), null spaces, a lexicographic level, the joint "
              "box, the distance constraints, pose-task rows, the tactile estimate, the pads' contacts, the depth cloud.",
    .m_size = -1,
    .m_methods = methods,
};

PyMODINIT_FUNC PyInit__kernels(void) {
    PyObject *mod = PyModule_Create(&module);
    if (mod == NULL) return NULL;
    if (PyModule_AddIntConstant(mod, "SOLVED", SOLVED) < 0 || PyModule_AddIntConstant(mod, "INFEASIBLE", INFEASIBLE) < 0 ||
        PyModule_AddIntConstant(mod, "NOT_CONVEX", NOT_CONVEX) < 0 || PyModule_AddIntConstant(mod, "MAX_N", MAX_N) < 0 ||
        PyModule_AddStringConstant(mod, "SOURCE_SHA256", SOURCE_SHA256) < 0 ||
        PyModule_AddIntConstant(mod, "BOX_ROWS", BOX_ROWS) < 0 ||
        PyModule_AddIntConstant(mod, "CAPSULE_COLUMNS", CAPSULE_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "OBSTACLE_COLUMNS", OBSTACLE_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "PAIR_COLUMNS", PAIR_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "TACTILE_COLUMNS", TACTILE_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "REFERENCE_COLUMNS", REFERENCE_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "SETTINGS", SETTINGS) < 0 ||
        PyModule_AddIntConstant(mod, "PAD_COLUMNS", PAD_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "CAMERA_COLUMNS", CAMERA_COLUMNS) < 0 ||
        PyModule_AddIntConstant(mod, "ACTIVATION_IDENTITY", ACTIVATION_IDENTITY) < 0 ||
        PyModule_AddIntConstant(mod, "ACTIVATION_RELU", ACTIVATION_RELU) < 0 ||
        PyModule_AddIntConstant(mod, "ACTIVATION_TANH", ACTIVATION_TANH) < 0 ||
        PyModule_AddIntConstant(mod, "ACTIVATION_LOGISTIC", ACTIVATION_LOGISTIC) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
