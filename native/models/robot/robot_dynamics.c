/* Each function repeats robot_model/dynamics.py (and description.joint_constants_of) operation for
 * operation, including the products with the zeros of ddq = 0 in the bias forces: a sum that adds
 * +0.0 to -0.0 gives +0.0, so even those change the bits. */
#include "robot_dynamics.h"

#include <math.h>
#include <string.h>

#define MAX ROBOT_MAX_JOINTS

/* Joint i's frame in its parent's at the current q: E (row-major) and the origin p. */
typedef struct {
    double e[9];
    double p[3];
} Frame;

void robot_prepare(RobotDynamics *robot) {
    int i, k, row, col;
    for (i = 0; i < robot->n; i++) {
        const double *r = robot->origin_rotation[i];
        double ax = robot->axis[i][0], ay = robot->axis[i][1], az = robot->axis[i][2];
        double m = robot->mass[i], cx = robot->com[i][0], cy = robot->com[i][1], cz = robot->com[i][2];
        const double *in = robot->inertia[i];
        double *u = robot->u[i], *big_u = robot->big_u[i];
        double skew[9];
        u[0] = r[0] * ax + r[1] * ay + r[2] * az;
        u[1] = r[3] * ax + r[4] * ay + r[5] * az;
        u[2] = r[6] * ax + r[7] * ay + r[8] * az;
        for (row = 0; row < 3; row++) {
            big_u[3 * row] = u[row] * ax;
            big_u[3 * row + 1] = u[row] * ay;
            big_u[3 * row + 2] = u[row] * az;
        }
        for (k = 0; k < 9; k++) robot->big_v[i][k] = r[k] - big_u[k];
        skew[0] = 0.0; skew[1] = -az; skew[2] = ay;
        skew[3] = az; skew[4] = 0.0; skew[5] = -ax;
        skew[6] = -ay; skew[7] = ax; skew[8] = 0.0;
        for (row = 0; row < 3; row++)
            for (col = 0; col < 3; col++)
                robot->big_w[i][3 * row + col] = r[3 * row] * skew[col] + r[3 * row + 1] * skew[3 + col]
                                                 + r[3 * row + 2] * skew[6 + col];
        robot->first_moment[i][0] = m * cx;
        robot->first_moment[i][1] = m * cy;
        robot->first_moment[i][2] = m * cz;
        robot->origin_inertia[i][0] = in[0] + m * (cy * cy + cz * cz);
        robot->origin_inertia[i][1] = in[1] - m * (cx * cy);
        robot->origin_inertia[i][2] = in[2] - m * (cx * cz);
        robot->origin_inertia[i][3] = in[3] + m * (cx * cx + cz * cz);
        robot->origin_inertia[i][4] = in[4] - m * (cy * cz);
        robot->origin_inertia[i][5] = in[5] + m * (cx * cx + cy * cy);
    }
}

/* joint_transforms: revolute E = U + cos q V + sin q W, p = p0; prismatic E = R0, p = p0 + q u. */
static void joint_transforms(const RobotDynamics *robot, const double *q, Frame *frames) {
    int i, k;
    for (i = 0; i < robot->n; i++) {
        const double *p0 = robot->origin_translation[i];
        double qi = q[i];
        Frame *f = frames + i;
        if (robot->joint_type[i] == ROBOT_REVOLUTE) {
            double c = cos(qi), s = sin(qi);
            for (k = 0; k < 9; k++) f->e[k] = robot->big_u[i][k] + c * robot->big_v[i][k] + s * robot->big_w[i][k];
            f->p[0] = p0[0];
            f->p[1] = p0[1];
            f->p[2] = p0[2];
        } else {
            const double *u = robot->u[i];
            memcpy(f->e, robot->origin_rotation[i], sizeof f->e);
            f->p[0] = p0[0] + qi * u[0];
            f->p[1] = p0[1] + qi * u[1];
            f->p[2] = p0[2] + qi * u[2];
        }
    }
}

/* The RNEA: velocities and accelerations root to tip, then body forces tip to root. */
static void newton_euler(const RobotDynamics *robot, Frame *frames, const double *dq, const double *ddq,
                         double gravity, double *tau) {
    double forces[MAX][6];
    double wx = 0.0, wy = 0.0, wz = 0.0, dwx = 0.0, dwy = 0.0, dwz = 0.0, ax = 0.0, ay = 0.0, az = gravity;
    double cfx = 0.0, cfy = 0.0, cfz = 0.0, cnx = 0.0, cny = 0.0, cnz = 0.0;
    int n = robot->n, i;
    for (i = 0; i < n; i++) {
        const double *e = frames[i].e, *p = frames[i].p, *s = robot->axis[i], *h = robot->first_moment[i];
        const double *io = robot->origin_inertia[i];
        double px = p[0], py = p[1], pz = p[2], sx = s[0], sy = s[1], sz = s[2];
        double hx = h[0], hy = h[1], hz = h[2], m = robot->mass[i];
        double ixx = io[0], ixy = io[1], ixz = io[2], iyy = io[3], iyz = io[4], izz = io[5];
        double tx, ty, tz, bx, by, bz, x, y, z, qd, qdd, fx, fy, fz, lx, ly, lz;
        /* acceleration of origin i in the parent's coordinates: a + dw x p + w x (w x p) */
        tx = wy * pz - wz * py;
        ty = wz * px - wx * pz;
        tz = wx * py - wy * px;
        bx = ax + (dwy * pz - dwz * py) + (wy * tz - wz * ty);
        by = ay + (dwz * px - dwx * pz) + (wz * tx - wx * tz);
        bz = az + (dwx * py - dwy * px) + (wx * ty - wy * tx);
        /* into frame i: E^T */
        x = e[0] * wx + e[3] * wy + e[6] * wz;
        y = e[1] * wx + e[4] * wy + e[7] * wz;
        z = e[2] * wx + e[5] * wy + e[8] * wz;
        wx = x; wy = y; wz = z;
        x = e[0] * dwx + e[3] * dwy + e[6] * dwz;
        y = e[1] * dwx + e[4] * dwy + e[7] * dwz;
        z = e[2] * dwx + e[5] * dwy + e[8] * dwz;
        dwx = x; dwy = y; dwz = z;
        ax = e[0] * bx + e[3] * by + e[6] * bz;
        ay = e[1] * bx + e[4] * by + e[7] * bz;
        az = e[2] * bx + e[5] * by + e[8] * bz;
        qd = dq[i];
        qdd = ddq[i];
        if (robot->joint_type[i] == ROBOT_REVOLUTE) {
            dwx = dwx + (wy * sz - wz * sy) * qd + sx * qdd;
            dwy = dwy + (wz * sx - wx * sz) * qd + sy * qdd;
            dwz = dwz + (wx * sy - wy * sx) * qd + sz * qdd;
            wx = wx + sx * qd;
            wy = wy + sy * qd;
            wz = wz + sz * qd;
        } else {
            ax = ax + 2.0 * (wy * sz - wz * sy) * qd + sx * qdd;
            ay = ay + 2.0 * (wz * sx - wx * sz) * qd + sy * qdd;
            az = az + 2.0 * (wx * sy - wy * sx) * qd + sz * qdd;
        }
        /* body force about origin i: f = m a + dw x h + w x (w x h), n = Io dw + w x (Io w) + h x a */
        tx = wy * hz - wz * hy;
        ty = wz * hx - wx * hz;
        tz = wx * hy - wy * hx;
        fx = m * ax + (dwy * hz - dwz * hy) + (wy * tz - wz * ty);
        fy = m * ay + (dwz * hx - dwx * hz) + (wz * tx - wx * tz);
        fz = m * az + (dwx * hy - dwy * hx) + (wx * ty - wy * tx);
        lx = ixx * wx + ixy * wy + ixz * wz;
        ly = ixy * wx + iyy * wy + iyz * wz;
        lz = ixz * wx + iyz * wy + izz * wz;
        forces[i][0] = fx;
        forces[i][1] = fy;
        forces[i][2] = fz;
        forces[i][3] = (ixx * dwx + ixy * dwy + ixz * dwz) + (wy * lz - wz * ly) + (hy * az - hz * ay);
        forces[i][4] = (ixy * dwx + iyy * dwy + iyz * dwz) + (wz * lx - wx * lz) + (hz * ax - hx * az);
        forces[i][5] = (ixz * dwx + iyz * dwy + izz * dwz) + (wx * ly - wy * lx) + (hx * ay - hy * ax);
    }
    for (i = n - 1; i >= 0; i--) {
        const double *own = forces[i], *s = robot->axis[i], *e = frames[i].e, *p = frames[i].p;
        double fx = own[0] + cfx, fy = own[1] + cfy, fz = own[2] + cfz;
        double nx = own[3] + cnx, ny = own[4] + cny, nz = own[5] + cnz;
        tau[i] = robot->joint_type[i] == ROBOT_REVOLUTE ? (s[0] * nx + s[1] * ny + s[2] * nz)
                                                         : (s[0] * fx + s[1] * fy + s[2] * fz);
        /* into the parent's coordinates: f' = E f, n' = E n + p x f' */
        cfx = e[0] * fx + e[1] * fy + e[2] * fz;
        cfy = e[3] * fx + e[4] * fy + e[5] * fz;
        cfz = e[6] * fx + e[7] * fy + e[8] * fz;
        cnx = (e[0] * nx + e[1] * ny + e[2] * nz) + (p[1] * cfz - p[2] * cfy);
        cny = (e[3] * nx + e[4] * ny + e[5] * nz) + (p[2] * cfx - p[0] * cfz);
        cnz = (e[6] * nx + e[7] * ny + e[8] * nz) + (p[0] * cfy - p[1] * cfx);
    }
}

/* The CRBA: composite inertias tip to root, then M_ij = S_j . (X_ji* I^c_i S_i). */
static void composite_inertia_matrix(const RobotDynamics *robot, Frame *frames, double *matrix) {
    double composite[MAX][10];       /* m, h (3), J (ixx ixy ixz iyy iyz izz) about origin i */
    int n = robot->n, i, j;
    for (i = 0; i < n; i++) {
        composite[i][0] = robot->mass[i];
        memcpy(composite[i] + 1, robot->first_moment[i], 3 * sizeof(double));
        memcpy(composite[i] + 4, robot->origin_inertia[i], 6 * sizeof(double));
    }
    for (i = n - 1; i > 0; i--) {
        const double *c = composite[i], *e = frames[i].e, *p = frames[i].p;
        double m = c[0], hx = c[1], hy = c[2], hz = c[3];
        double jxx = c[4], jxy = c[5], jxz = c[6], jyy = c[7], jyz = c[8], jzz = c[9];
        double e0 = e[0], e1 = e[1], e2 = e[2], e3 = e[3], e4 = e[4], e5 = e[5], e6 = e[6], e7 = e[7], e8 = e[8];
        double px = p[0], py = p[1], pz = p[2];
        double rx, ry, rz, b0, b1, b2, b3, b4, b5, b6, b7, b8, rp2, pp;
        double *parent = composite[i - 1];
        rx = e0 * hx + e1 * hy + e2 * hz;
        ry = e3 * hx + e4 * hy + e5 * hz;
        rz = e6 * hx + e7 * hy + e8 * hz;
        b0 = e0 * jxx + e1 * jxy + e2 * jxz;
        b1 = e0 * jxy + e1 * jyy + e2 * jyz;
        b2 = e0 * jxz + e1 * jyz + e2 * jzz;
        b3 = e3 * jxx + e4 * jxy + e5 * jxz;
        b4 = e3 * jxy + e4 * jyy + e5 * jyz;
        b5 = e3 * jxz + e4 * jyz + e5 * jzz;
        b6 = e6 * jxx + e7 * jxy + e8 * jxz;
        b7 = e6 * jxy + e7 * jyy + e8 * jyz;
        b8 = e6 * jxz + e7 * jyz + e8 * jzz;
        rp2 = 2.0 * (rx * px + ry * py + rz * pz);
        pp = px * px + py * py + pz * pz;
        parent[0] += m;
        parent[1] += rx + m * px;
        parent[2] += ry + m * py;
        parent[3] += rz + m * pz;
        parent[4] += (b0 * e0 + b1 * e1 + b2 * e2) + (rp2 - 2.0 * (px * rx)) + m * (pp - px * px);
        parent[5] += (b0 * e3 + b1 * e4 + b2 * e5) - (px * ry + rx * py) - m * (px * py);
        parent[6] += (b0 * e6 + b1 * e7 + b2 * e8) - (px * rz + rx * pz) - m * (px * pz);
        parent[7] += (b3 * e3 + b4 * e4 + b5 * e5) + (rp2 - 2.0 * (py * ry)) + m * (pp - py * py);
        parent[8] += (b3 * e6 + b4 * e7 + b5 * e8) - (py * rz + ry * pz) - m * (py * pz);
        parent[9] += (b6 * e6 + b7 * e7 + b8 * e8) + (rp2 - 2.0 * (pz * rz)) + m * (pp - pz * pz);
    }
    for (i = 0; i < n; i++) {
        const double *c = composite[i], *s = robot->axis[i];
        double m = c[0], hx = c[1], hy = c[2], hz = c[3];
        double jxx = c[4], jxy = c[5], jxz = c[6], jyy = c[7], jyz = c[8], jzz = c[9];
        double sx = s[0], sy = s[1], sz = s[2], fx, fy, fz, nx, ny, nz;
        if (robot->joint_type[i] == ROBOT_REVOLUTE) {
            fx = sy * hz - sz * hy;                  /* S = (s, 0): f = s x h, n = J s */
            fy = sz * hx - sx * hz;
            fz = sx * hy - sy * hx;
            nx = jxx * sx + jxy * sy + jxz * sz;
            ny = jxy * sx + jyy * sy + jyz * sz;
            nz = jxz * sx + jyz * sy + jzz * sz;
            matrix[i * n + i] = sx * nx + sy * ny + sz * nz;
        } else {
            fx = m * sx;                             /* S = (0, s): f = m s, n = h x s */
            fy = m * sy;
            fz = m * sz;
            nx = hy * sz - hz * sy;
            ny = hz * sx - hx * sz;
            nz = hx * sy - hy * sx;
            matrix[i * n + i] = sx * fx + sy * fy + sz * fz;
        }
        for (j = i - 1; j >= 0; j--) {
            const double *e = frames[j + 1].e, *p = frames[j + 1].p, *t = robot->axis[j];
            double gx = e[0] * fx + e[1] * fy + e[2] * fz;
            double gy = e[3] * fx + e[4] * fy + e[5] * fz;
            double gz = e[6] * fx + e[7] * fy + e[8] * fz;
            double mx = (e[0] * nx + e[1] * ny + e[2] * nz) + (p[1] * gz - p[2] * gy);
            double my = (e[3] * nx + e[4] * ny + e[5] * nz) + (p[2] * gx - p[0] * gz);
            double mz = (e[6] * nx + e[7] * ny + e[8] * nz) + (p[0] * gy - p[1] * gx);
            double value;
            nx = mx; ny = my; nz = mz;
            fx = gx; fy = gy; fz = gz;
            value = robot->joint_type[j] == ROBOT_REVOLUTE ? (t[0] * nx + t[1] * ny + t[2] * nz)
                                                            : (t[0] * fx + t[1] * fy + t[2] * fz);
            matrix[i * n + j] = value;
            matrix[j * n + i] = value;
        }
    }
    for (i = 0; i < n; i++)                          /* the rotor inertia on the diagonal (_with_armature) */
        if (robot->armature[i] != 0.0) matrix[i * n + i] += robot->armature[i];
}

void robot_inverse_dynamics(const RobotDynamics *robot, const double *q, const double *dq, const double *ddq,
                            double *tau) {
    Frame frames[MAX];
    int i;
    joint_transforms(robot, q, frames);
    newton_euler(robot, frames, dq, ddq, robot->gravity, tau);
    for (i = 0; i < robot->n; i++)
        if (robot->armature[i] != 0.0) tau[i] = tau[i] + robot->armature[i] * ddq[i];
}

void robot_bias_forces(const RobotDynamics *robot, const double *q, const double *dq, double *out) {
    double zeros[MAX] = {0.0};
    robot_inverse_dynamics(robot, q, dq, zeros, out);
}

void robot_gravity_forces(const RobotDynamics *robot, const double *q, double *out) {
    double zeros[MAX] = {0.0};
    robot_inverse_dynamics(robot, q, zeros, zeros, out);
}

void robot_inertia_matrix(const RobotDynamics *robot, const double *q, double *matrix) {
    Frame frames[MAX];
    joint_transforms(robot, q, frames);
    composite_inertia_matrix(robot, frames, matrix);
}

void robot_inertia_and_bias(const RobotDynamics *robot, const double *q, const double *dq, double *matrix,
                            double *bias) {
    double zeros[MAX] = {0.0};
    Frame frames[MAX];
    joint_transforms(robot, q, frames);
    composite_inertia_matrix(robot, frames, matrix);
    newton_euler(robot, frames, dq, zeros, robot->gravity, bias);
}

int robot_cholesky_solve(int n, const double *matrix, const double *rhs, double *x) {
    double lower[MAX * MAX], y[MAX], out[MAX];
    int i, j, k;
    for (j = 0; j < n; j++) {                        /* cholesky_factor, column by column */
        const double *row_j = lower + j * n;
        double s = matrix[j * n + j], d;
        for (k = 0; k < j; k++) s -= row_j[k] * row_j[k];
        if (!(s > 0.0)) return -1;
        d = sqrt(s);
        lower[j * n + j] = d;
        for (i = j + 1; i < n; i++) {
            double *row_i = lower + i * n;
            s = matrix[i * n + j];
            for (k = 0; k < j; k++) s -= row_i[k] * row_j[k];
            row_i[j] = s / d;
        }
    }
    for (i = 0; i < n; i++) {
        double s = rhs[i];
        for (k = 0; k < i; k++) s -= lower[i * n + k] * y[k];
        y[i] = s / lower[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) {
        double s = y[i];
        for (k = i + 1; k < n; k++) s -= lower[k * n + i] * out[k];
        out[i] = s / lower[i * n + i];
    }
    memcpy(x, out, (size_t)n * sizeof(double));
    return 0;
}

int robot_forward_dynamics(const RobotDynamics *robot, const double *q, const double *dq, const double *tau,
                           double *ddq) {
    double zeros[MAX] = {0.0};
    Frame frames[MAX];
    double matrix[MAX * MAX], bias[MAX], rhs[MAX];
    int i;
    joint_transforms(robot, q, frames);
    newton_euler(robot, frames, dq, zeros, robot->gravity, bias);
    for (i = 0; i < robot->n; i++) rhs[i] = tau[i] - bias[i];
    composite_inertia_matrix(robot, frames, matrix);
    return robot_cholesky_solve(robot->n, matrix, rhs, ddq);
}

double robot_kinetic_energy(const RobotDynamics *robot, const double *q, const double *dq) {
    Frame frames[MAX];
    double wx = 0.0, wy = 0.0, wz = 0.0, vx = 0.0, vy = 0.0, vz = 0.0, energy = 0.0;
    int i;
    joint_transforms(robot, q, frames);
    for (i = 0; i < robot->n; i++) {
        const double *e = frames[i].e, *p = frames[i].p, *s = robot->axis[i], *h = robot->first_moment[i];
        const double *io = robot->origin_inertia[i];
        double m = robot->mass[i], hx = h[0], hy = h[1], hz = h[2];
        double bx = vx + (wy * p[2] - wz * p[1]);
        double by = vy + (wz * p[0] - wx * p[2]);
        double bz = vz + (wx * p[1] - wy * p[0]);
        double x = e[0] * wx + e[3] * wy + e[6] * wz;
        double y = e[1] * wx + e[4] * wy + e[7] * wz;
        double z = e[2] * wx + e[5] * wy + e[8] * wz;
        double lx, ly, lz, cross;
        wx = x; wy = y; wz = z;
        vx = e[0] * bx + e[3] * by + e[6] * bz;
        vy = e[1] * bx + e[4] * by + e[7] * bz;
        vz = e[2] * bx + e[5] * by + e[8] * bz;
        if (robot->joint_type[i] == ROBOT_REVOLUTE) {
            wx = wx + s[0] * dq[i];
            wy = wy + s[1] * dq[i];
            wz = wz + s[2] * dq[i];
        } else {
            vx = vx + s[0] * dq[i];
            vy = vy + s[1] * dq[i];
            vz = vz + s[2] * dq[i];
        }
        lx = io[0] * wx + io[1] * wy + io[2] * wz;
        ly = io[1] * wx + io[3] * wy + io[4] * wz;
        lz = io[2] * wx + io[4] * wy + io[5] * wz;
        cross = vx * (wy * hz - wz * hy) + vy * (wz * hx - wx * hz) + vz * (wx * hy - wy * hx);
        energy += 0.5 * (m * (vx * vx + vy * vy + vz * vz) + 2.0 * cross + (wx * lx + wy * ly + wz * lz));
        if (robot->armature[i] != 0.0) energy += 0.5 * robot->armature[i] * (dq[i] * dq[i]);   /* the rotor's */
    }
    return energy;
}

double robot_potential_energy(const RobotDynamics *robot, const double *q) {
    Frame frames[MAX];
    double r0 = 0.0, r1 = 0.0, r2 = 1.0, height = 0.0, total = 0.0;
    int i;
    joint_transforms(robot, q, frames);
    for (i = 0; i < robot->n; i++) {
        const double *e = frames[i].e, *p = frames[i].p, *h = robot->first_moment[i];
        double a, b, c;
        height += r0 * p[0] + r1 * p[1] + r2 * p[2];
        a = r0 * e[0] + r1 * e[3] + r2 * e[6];
        b = r0 * e[1] + r1 * e[4] + r2 * e[7];
        c = r0 * e[2] + r1 * e[5] + r2 * e[8];
        r0 = a; r1 = b; r2 = c;
        total += robot->mass[i] * height + (r0 * h[0] + r1 * h[1] + r2 * h[2]);
    }
    return robot->gravity * total;
}

int robot_dynamics_struct_size(void) {
    return (int)sizeof(RobotDynamics);
}

double robot_damping_stiffness(const RobotDynamics *robot, const double *q, double keep, const double *damping) {
    double inertia[MAX * MAX], unit[MAX], column[MAX], total = 0.0;
    int i, j, any = 0, n = robot->n;
    for (i = 0; i < n; i++) if (damping[i] != 0.0) any = 1;
    if (!any) return 0.0;
    robot_inertia_matrix(robot, q, inertia);
    for (i = 0; i < n; i++) {
        if (damping[i] == 0.0) continue;
        for (j = 0; j < n; j++) unit[j] = j == i ? 1.0 : 0.0;
        if (robot_cholesky_solve(n, inertia, unit, column) != 0) return -1.0;
        total += damping[i] * column[i];
    }
    return keep * total;
}

int robot_stiff_substeps(double stiffness, double step, int substeps) {
    double needed = step * stiffness / ROBOT_DAMPING_STEP_LIMIT;
    if (!(needed > (double)substeps)) return substeps;
    if (needed >= (double)ROBOT_MAX_STIFF_SUBSTEPS) return ROBOT_MAX_STIFF_SUBSTEPS;
    return (int)ceil(needed);
}
