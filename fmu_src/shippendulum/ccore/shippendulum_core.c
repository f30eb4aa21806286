/*
 * Compiled core of shippendulum: the same Kane formulation as dynamics.py
 * (paper section 4, with the corrections documented there), and the
 * Dormand–Prince 5(4) step integrator of integrate.py, in plain C99.
 *
 * Conventions are those of the Python code (model-contract.md): column-vector
 * rotation matrices R (v_N = R v_local), generalized speeds
 * xdot = [ship omega (S), ship translational speed (S), 4 x joint omega (child)],
 * nine auxiliary translational speeds at knee, waist, neck for the joint forces.
 *
 * The matrices of Eqs. 9-12 are assembled from the partial velocity blocks
 * V_Q^k (27 x 3) and W^k (18 x 3) exactly as in dynamics.py.  The products
 * B xdot and C xdot are evaluated as vectors, V_Q-dot^T xdot being the
 * velocity-product acceleration of each centre of mass (and W-dot^T xdot
 * that of each link's angular velocity): the same quantities, without
 * forming the 27 x 18 matrices B and C.
 *
 * No Python API is used: the library is loaded with ctypes.
 */
#include <math.h>
#include <string.h>

#define NL 4          /* links */
#define NS 18         /* generalized speeds */
#define NR 27         /* rows: speeds + auxiliary */
#define NPARAM 65     /* mass 4, com 12, distal 12, inertia 36, g 1 */
#define NOUT 45       /* omegadot 12, joint_F 12, joint_M 12, deck_F 3, deck_M 3, com 3 */
#define SINGULARITY_COS 1.0e-3

/* status codes of sp_advance */
#define SP_OK 0
#define SP_SINGULAR 1     /* detail: joint index */
#define SP_UNDERFLOW 2
#define SP_NONFINITE 3
#define SP_NOT_SPD 4

typedef double m3[3][3];

static void bryant(const double a[3], m3 R)
{
    double cx = cos(a[0]), cy = cos(a[1]), cz = cos(a[2]);
    double sx = sin(a[0]), sy = sin(a[1]), sz = sin(a[2]);
    R[0][0] = cy * cz;                 R[0][1] = -cy * sz;                R[0][2] = sy;
    R[1][0] = sx * sy * cz + cx * sz;  R[1][1] = -sx * sy * sz + cx * cz; R[1][2] = -sx * cy;
    R[2][0] = -cx * sy * cz + sx * sz; R[2][1] = cx * sy * sz + sx * cz;  R[2][2] = cx * cy;
}

static void mm(const m3 A, const m3 B, m3 C)
{
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            C[i][j] = A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j];
}

static void mv(const m3 A, const double v[3], double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = A[i][0] * v[0] + A[i][1] * v[1] + A[i][2] * v[2];
}

static void mtv(const m3 A, const double v[3], double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = A[0][i] * v[0] + A[1][i] * v[1] + A[2][i] * v[2];
}

static void cross(const double a[3], const double b[3], double c[3])
{
    double x = a[1] * b[2] - a[2] * b[1];
    double y = a[2] * b[0] - a[0] * b[2];
    double z = a[0] * b[1] - a[1] * b[0];
    c[0] = x; c[1] = y; c[2] = z;
}

/* block = R^T [L]x, the row-vector partial-velocity block of a lever L (N components) */
static void rt_skew(const m3 R, const double L[3], double blk[3][3])
{
    /* [L]x columns: (0, L2, -L1), (-L2, 0, L0), (L1, -L0, 0) */
    double S[3][3] = {{0.0, -L[2], L[1]}, {L[2], 0.0, -L[0]}, {-L[1], L[0], 0.0}};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            blk[i][j] = R[0][i] * S[0][j] + R[1][i] * S[1][j] + R[2][i] * S[2][j];
}

/* Cholesky solve of the n x n SPD system M x = b (M row-major, overwritten). */
static int cholesky_solve(int n, double *M, double *b)
{
    for (int j = 0; j < n; j++) {
        double d = M[j * n + j];
        for (int k = 0; k < j; k++) d -= M[j * n + k] * M[j * n + k];
        if (!(d > 0.0)) return SP_NOT_SPD;
        d = sqrt(d);
        M[j * n + j] = d;
        for (int i = j + 1; i < n; i++) {
            double s = M[i * n + j];
            for (int k = 0; k < j; k++) s -= M[i * n + k] * M[j * n + k];
            M[i * n + j] = s / d;
        }
    }
    for (int i = 0; i < n; i++) {
        double s = b[i];
        for (int k = 0; k < i; k++) s -= M[i * n + k] * b[k];
        b[i] = s / M[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (int k = i + 1; k < n; k++) s -= M[k * n + i] * b[k];
        b[i] = s / M[i * n + i];
    }
    return SP_OK;
}

/*
 * Accelerations and loads for one state (dynamics.solve_dynamics); with loads = 0 only
 * the rows of the free joints are assembled and only omegadot (12) is written.
 *
 * params: NPARAM doubles; theta, omega, tau: 12 (joint-major); ship: 12 in contract
 * order (accelerations gravity-free, or a specific force if accel_includes_gravity);
 * free: 4 ints.
 * out: NOUT doubles.  omega of locked joints is ignored.
 */
static int evaluate(const double *params, const double *theta, const double *omega_in,
                    const double *ship_in, const double *tau, const int *free,
                    int accel_includes_gravity, int loads, double *out)
{
    const double *mass = params, *com = params + 4, *distal = params + 16, *inertia = params + 28;
    const double g = params[64];
    double omega[12];
    m3 R[5], Rj, I0[NL];
    double w[5][3], rc[NL][3], rd[NL][3];

    double ship[12];
    for (int j = 0; j < 12; j++) omega[j] = free[j / 3] ? omega_in[j] : 0.0;
    memcpy(ship, ship_in, sizeof ship);
    bryant(ship, R[0]);
    if (accel_includes_gravity)      /* specific force a - g: add g (N: -Z) back, S components */
        for (int i = 0; i < 3; i++) ship[9 + i] -= g * R[0][2][i];
    mv(R[0], ship + 3, w[0]);
    for (int k = 0; k < NL; k++) {
        double t[3];
        bryant(theta + 3 * k, Rj);
        mm(R[k], Rj, R[k + 1]);
        mv(R[k + 1], omega + 3 * k, t);
        for (int i = 0; i < 3; i++) w[k + 1][i] = w[k][i] + t[i];
        mv(R[k + 1], com + 3 * k, rc[k]);
        mv(R[k + 1], distal + 3 * k, rd[k]);
        /* Eq. 17 (column form): I0 = R I R^T */
        m3 Il, T1;
        memcpy(Il, inertia + 9 * k, sizeof(m3));
        mm(R[k + 1], Il, T1);
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                I0[k][a][b] = T1[a][0] * R[k + 1][b][0] + T1[a][1] * R[k + 1][b][1]
                              + T1[a][2] * R[k + 1][b][2];
    }

    /* partial velocities V_Q^k (27 x 3) and partial angular velocities W^k (18 x 3) */
    double VQ[NL][NR][3], W[NL][NS][3];
    memset(VQ, 0, sizeof VQ);
    memset(W, 0, sizeof W);
    for (int k = 0; k < NL; k++) {
        double L[3];
        /* lever from each joint l <= k to G_k, N components */
        for (int l = k; l >= 0; l--) {
            if (l == k) memcpy(L, rc[k], sizeof L);
            else for (int i = 0; i < 3; i++) L[i] += rd[l][i];
            rt_skew(R[l + 1], L, (double (*)[3])VQ[k][6 + 3 * l]);
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) W[k][6 + 3 * l + i][j] = R[l + 1][j][i];
        }
        rt_skew(R[0], L, (double (*)[3])VQ[k][0]);           /* ship rotation: lever ankle->G_k */
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                VQ[k][3 + i][j] = R[0][j][i];                 /* ship translation, once */
                W[k][i][j] = R[0][j][i];
            }
        for (int l = 1; l <= k; l++)                          /* auxiliary joint translations */
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++) VQ[k][18 + 3 * (l - 1) + i][j] = R[l + 1][j][i];
    }

    /* velocity-product accelerations (B xdot, with v_ship = 0) and the gyroscopic term */
    double F[NL][3], T[NL][3], aj[3] = {0.0, 0.0, 0.0}, alpha[3] = {0.0, 0.0, 0.0};
    double tauN[NL][3];
    for (int k = 0; k < NL; k++) mv(R[k + 1], tau + 3 * k, tauN[k]);
    for (int k = 0; k < NL; k++) {
        double t[3], u[3], aG[3], Iw[3], h[3], Ia[3];
        mv(R[k + 1], omega + 3 * k, t);
        cross(w[k + 1], t, u);
        for (int i = 0; i < 3; i++) alpha[i] += u[i];       /* W-dot^T xdot */
        cross(w[k + 1], rc[k], t);
        cross(w[k + 1], t, u);
        cross(alpha, rc[k], t);
        for (int i = 0; i < 3; i++) aG[i] = aj[i] + t[i] + u[i];   /* V_Q-dot^T xdot */
        cross(w[k + 1], rd[k], t);
        cross(w[k + 1], t, u);
        cross(alpha, rd[k], h);
        for (int i = 0; i < 3; i++) aj[i] += h[i] + u[i];
        mv(I0[k], w[k + 1], Iw);
        cross(w[k + 1], Iw, h);                               /* w x (I w): corrected Eq. 11 */
        mv(I0[k], alpha, Ia);
        for (int i = 0; i < 3; i++) {
            double grav = (i == 2) ? -g : 0.0;
            F[k][i] = mass[k] * (grav - aG[i]);
            double mom = tauN[k][i] - (k + 1 < NL ? tauN[k + 1][i] : 0.0);
            T[k][i] = mom - Ia[i] - h[i];
        }
    }

    /* d = f - (B + C) xdot (27 rows) and A (27 x 18), Eqs. 9-12.  Link k moves with the
       ship's speeds and joints 0..k only: rows and columns beyond those are zero blocks and
       are skipped; the 18 x 18 part is symmetric and filled from its lower half. */
    double d[NR], A[NR][NS];
    memset(d, 0, sizeof d);
    memset(A, 0, sizeof A);
    for (int k = 0; k < NL; k++) {
        const int nk = 9 + 3 * k;              /* rows/columns 0..nk-1 are nonzero */
        double WI[NS][3];
        for (int r = 0; r < nk; r++)
            for (int j = 0; j < 3; j++)
                WI[r][j] = W[k][r][0] * I0[k][0][j] + W[k][r][1] * I0[k][1][j]
                           + W[k][r][2] * I0[k][2][j];
        for (int r = 0; r < nk; r++) {
            if (!loads && (r < 6 || !free[(r - 6) / 3])) continue;  /* only the solved rows */
            const double *v = VQ[k][r], *wr = W[k][r];
            d[r] += v[0] * F[k][0] + v[1] * F[k][1] + v[2] * F[k][2]
                    + wr[0] * T[k][0] + wr[1] * T[k][1] + wr[2] * T[k][2];
            for (int c = 0; c <= r; c++) {
                const double *u = VQ[k][c], *wc = W[k][c];
                A[r][c] += mass[k] * (v[0] * u[0] + v[1] * u[1] + v[2] * u[2])
                           + WI[r][0] * wc[0] + WI[r][1] * wc[1] + WI[r][2] * wc[2];
            }
        }
        for (int r = 18; r < (loads ? 18 + 3 * k : 18); r++) {  /* auxiliary rows (loads) */
            const double *v = VQ[k][r];
            d[r] += v[0] * F[k][0] + v[1] * F[k][1] + v[2] * F[k][2];
            for (int c = 0; c < nk; c++) {
                const double *u = VQ[k][c];
                A[r][c] += mass[k] * (v[0] * u[0] + v[1] * u[1] + v[2] * u[2]);
            }
        }
    }
    for (int r = 0; r < NS; r++)
        for (int c = r + 1; c < NS; c++) A[r][c] = A[c][r];

    /* prescribed ship (Eqs. 20-22), locked joints removed (section 4.4) */
    double xdd[NS];
    memset(xdd, 0, sizeof xdd);
    for (int i = 0; i < 3; i++) {
        xdd[i] = ship[6 + i];
        xdd[3 + i] = ship[9 + i];
    }
    int idx[12], n = 0;
    for (int j = 0; j < 12; j++)
        if (free[j / 3]) idx[n++] = 6 + j;
    if (n) {
        double M[144], b[12];
        for (int a = 0; a < n; a++) {
            double s = d[idx[a]];
            for (int c = 0; c < 6; c++) s -= A[idx[a]][c] * xdd[c];
            b[a] = s;
            for (int c = 0; c < n; c++) M[a * n + c] = A[idx[a]][idx[c]];
        }
        int st = cholesky_solve(n, M, b);
        if (st) return st;
        for (int a = 0; a < n; a++) xdd[idx[a]] = b[a];
    }
    if (!loads) {  /* the integrator needs the accelerations only */
        for (int j = 0; j < 12; j++) out[j] = xdd[6 + j];
        return SP_OK;
    }
    double res[NR];
    for (int r = 0; r < NR; r++) {
        double s = -d[r];
        for (int c = 0; c < NS; c++) s += A[r][c] * xdd[c];
        res[r] = s;
    }

    /* outputs: omegadot, joint_F, joint_M, deck_F, deck_M, com */
    double *od = out, *jF = out + 12, *jM = out + 24, *dF = out + 36, *dM = out + 39,
           *cm = out + 42;
    for (int j = 0; j < 12; j++) {
        od[j] = xdd[6 + j];
        jM[j] = tau[j] + (free[j / 3] ? 0.0 : res[6 + j]);   /* Eq. 25: locked-joint moments */
    }
    for (int i = 0; i < 3; i++) dF[i] = res[3 + i];
    {
        m3 RSA; /* shank relative to S: R0^T R1 */
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                RSA[a][b] = R[0][0][a] * R[1][0][b] + R[0][1][a] * R[1][1][b]
                            + R[0][2][a] * R[1][2][b];
        double t[3];
        mv(RSA, tau, t);
        for (int i = 0; i < 3; i++) dM[i] = res[i] + t[i];   /* ankle control reaction */
        mtv(RSA, dF, jF);
    }
    for (int i = 0; i < 9; i++) jF[3 + i] = res[18 + i];
    {
        double joint[3] = {0.0, 0.0, 0.0}, s[3] = {0.0, 0.0, 0.0}, mt = 0.0;
        for (int k = 0; k < NL; k++) {
            for (int i = 0; i < 3; i++) {
                s[i] += mass[k] * (joint[i] + rc[k][i]);
                joint[i] += rd[k][i];
            }
            mt += mass[k];
        }
        for (int i = 0; i < 3; i++) s[i] /= mt;
        mtv(R[0], s, cm);
    }
    return SP_OK;
}

int sp_evaluate(const double *params, const double *theta, const double *omega,
                const double *ship, const double *tau, const int *free,
                int accel_includes_gravity, double *out)
{
    return evaluate(params, theta, omega, ship, tau, free, accel_includes_gravity, 1, out);
}

/* ---------------------------------------------------------------------------------------- */
/* First-order form (Eq. 28) and the Dormand-Prince 5(4) integrator of integrate.py          */

typedef struct {
    const double *params, *ship, *tau;
    const int *free;
    int aig;
    double out[NOUT];
    int detail;
} rhs_ctx;

static int rhs(rhs_ctx *c, const double *y, double *dy)
{
    int st = evaluate(c->params, y, y + 12, c->ship, c->tau, c->free, c->aig, 0, c->out);
    if (st) return st;
    for (int j = 0; j < NL; j++) {
        double *td = dy + 3 * j;
        if (!c->free[j]) {
            td[0] = td[1] = td[2] = 0.0;
            continue;
        }
        double yv = y[3 * j + 1], zv = y[3 * j + 2];
        double cy = cos(yv), sy = sin(yv), cz = cos(zv), sz = sin(zv);
        if (fabs(cy) < SINGULARITY_COS) {
            c->detail = j;
            return SP_SINGULAR;
        }
        const double *om = y + 12 + 3 * j;
        td[0] = (cz * om[0] - sz * om[1]) / cy;
        td[1] = sz * om[0] + cz * om[1];
        td[2] = (-sy * cz * om[0] + sy * sz * om[1]) / cy + om[2];
    }
    memcpy(dy + 12, c->out, 12 * sizeof(double));
    return SP_OK;
}

/* Dormand-Prince 5(4) tableau (the nodes c_i are not needed: the right-hand side is
   autonomous over a step, inputs being held) */
static const double DP_A[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84},
};
static const double DP_B[7] = {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784,
                               11.0 / 84, 0.0};
static const double DP_B4[7] = {5179.0 / 57600, 0.0, 7571.0 / 16695, 393.0 / 640,
                                -92097.0 / 339200, 187.0 / 2100, 1.0 / 40};

/*
 * Integrate dt seconds with inputs held (integrate.integrate_interval): y = [theta, omega]
 * (24), updated in place.  *h: in, first trial step (<= 0: 1e-3); out, suggested next step.
 * atol = atol_factor * rtol.  Returns a status; *detail the singular joint, *nfev the
 * number of right-hand-side evaluations.  On SP_SINGULAR, y holds the trial state that
 * reached the singularity (the caller keeps its own copy of the start state).
 */
int sp_advance(const double *params, const double *ship, const double *tau, const int *free,
               int accel_includes_gravity, double *y, double dt, double rtol, double atol_factor,
               double *h, int *detail, long *nfev)
{
    rhs_ctx c = {params, ship, tau, free, accel_includes_gravity, {0}, -1};
    const int n = 24;
    double k[7][24], yt[24], ynew[24];
    double atol = atol_factor * rtol, t = 0.0, hh = (*h > 0.0) ? *h : 1e-3;
    long steps = 0, evals = 1;
    int st = rhs(&c, y, k[0]);
    while (st == SP_OK && t < dt) {
        int truncated = hh >= dt - t;
        double hs = truncated ? dt - t : hh;
        for (int s = 1; s < 7 && st == SP_OK; s++) {
            for (int i = 0; i < n; i++) {
                double acc = 0.0;
                for (int q = 0; q < s; q++) acc += DP_A[s][q] * k[q][i];
                yt[i] = y[i] + hs * acc;
            }
            st = rhs(&c, yt, k[s]);
            evals++;
        }
        if (st == SP_SINGULAR) memcpy(y, yt, sizeof yt);  /* report the offending state */
        if (st) break;
        double en = 0.0;
        for (int i = 0; i < n; i++) {
            double acc = 0.0, e = 0.0;
            for (int q = 0; q < 6; q++) acc += DP_B[q] * k[q][i];
            for (int q = 0; q < 7; q++) e += (DP_B[q] - DP_B4[q]) * k[q][i];
            ynew[i] = y[i] + hs * acc;
            double sc = atol + rtol * fmax(fabs(y[i]), fabs(ynew[i]));
            double r = hs * e / sc;
            en += r * r;
        }
        en = sqrt(en / n);
        if (!isfinite(en)) { st = SP_NONFINITE; break; }
        if (en <= 1.0) {
            t = truncated ? dt : t + hs;
            memcpy(y, ynew, sizeof ynew);
            memcpy(k[0], k[6], sizeof k[0]);
            double grown = hs * (en > 0.0 ? fmin(5.0, 0.9 * pow(en, -0.2)) : 5.0);
            hh = truncated ? fmax(hh, grown) : grown;
        } else {
            hh = hs * fmax(0.2, 0.9 * pow(en, -0.2));
        }
        steps++;
        if (hh < 1e-14 * fmax(1.0, dt) || steps > 1000000) { st = SP_UNDERFLOW; break; }
    }
    *h = hh;
    *detail = c.detail;
    *nfev = evals;
    return st;
}

int sp_abi_version(void) { return 2; }
