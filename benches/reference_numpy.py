"""Independent numpy references for swarmsmc: the swarm gradient and the closed loop.

Written from the paper and shared/paper/NOTES.md, not from the Rust source (which was
read only for the order of the operations inside one step). Used by
``tests/python/test_numpy_reference.py`` (agreement) and ``benches/compare.py`` (speed).

- :func:`gradient_numpy`: eq. (6)'s gradient exactly as a researcher writes it, with the
  (N, N, 2) broadcast of ANCHORS.md.
- :func:`gradient_numpy_tuned`: the same maths on separate (N, N) planes, with in-place
  ufuncs, reused buffers and einsum row sums.
- :func:`gradient_numba`: a numba ``@njit(parallel=True)`` loop (``prange`` over i,
  ``math.exp``); numba is imported on first use, see :func:`numba_available`.
- :class:`ClosedLoopNumpy`: point-mass UAVs (eq. 10) under the "equivalent" sliding-mode
  law of NOTES.md, Khatib circles (eq. 33) and SGC guidance (eqs. 8, 9), RK4 with the
  control held over the step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

G = 32.174  # ft/s^2
FD_STEP = 0.01  # ft, kept for the finite-difference cross-check of obstacle_rate
KHATIB_FLOOR = 0.01  # rho is floored at this fraction of rho0


# --------------------------------------------------------------------------------------
# The swarm gradient, eq. (6): g_i = sum_{j != i} (x_i - x_j) (c1 - c2 exp(-|x_i - x_j|^2/c3))


def gradient_numpy(X, c1, c2, c3):
    """The researcher's broadcasting version (ANCHORS.md): (N, N, 2) temporaries."""
    x = np.asarray(X, dtype=np.float64)
    d = x[:, None, :] - x[None, :, :]
    r2 = (d * d).sum(-1)
    w = c1 - c2 * np.exp(-r2 / c3)
    return (d * w[:, :, None]).sum(1)


class _Planes:
    """Reusable (N, N) buffers for :func:`gradient_numpy_tuned`."""

    def __init__(self, n):
        self.n = n
        self.dx = np.empty((n, n))
        self.dy = np.empty((n, n))
        self.w = np.empty((n, n))
        self.t = np.empty((n, n))


_PLANES: dict[int, _Planes] = {}


def _planes(n):
    p = _PLANES.get(n)
    if p is None:
        _PLANES.clear()  # keep one size: the (N, N) planes are 512 MB at N = 4000
        p = _PLANES[n] = _Planes(n)
    return p


def gradient_numpy_tuned(X, c1, c2, c3, clamp=-500.0):
    """Separate x/y planes, in-place ufuncs, reused buffers, einsum row sums.

    ``clamp`` bounds the exponent from below (like the Rust kernel's ``EXP_CLAMP``):
    ``exp(-500)`` is 7e-218, invisible next to c1, and it keeps numpy's SIMD exp off its
    slow underflow path in spread swarms. ``clamp=None`` skips it.
    """
    X = np.asarray(X, dtype=np.float64)
    n = X.shape[0]
    p = _planes(n)
    x = X[:, 0]
    y = X[:, 1]
    np.subtract.outer(x, x, out=p.dx)
    np.subtract.outer(y, y, out=p.dy)
    w, t = p.w, p.t
    np.multiply(p.dx, p.dx, out=w)
    np.multiply(p.dy, p.dy, out=t)
    w += t
    w *= -1.0 / c3
    if clamp is not None:
        np.maximum(w, clamp, out=w)
    np.exp(w, out=w)
    w *= -c2
    w += c1
    g = np.empty((n, 2))
    g[:, 0] = np.einsum("ij,ij->i", p.dx, w)
    g[:, 1] = np.einsum("ij,ij->i", p.dy, w)
    return g


_NUMBA: dict[str, object] = {}


def numba_available():
    """Whether numba can be imported (it is the bench-only ``[bench]`` extra)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _numba_kernels():
    if not _NUMBA:
        import numba

        @numba.njit(parallel=True, cache=False)
        def grad(X, c1, c2, c3, out):
            n = X.shape[0]
            inv = 1.0 / c3
            for i in numba.prange(n):
                xi = X[i, 0]
                yi = X[i, 1]
                ax = 0.0
                ay = 0.0
                for j in range(n):
                    dx = xi - X[j, 0]
                    dy = yi - X[j, 1]
                    w = c1 - c2 * math.exp(-(dx * dx + dy * dy) * inv)
                    ax += dx * w
                    ay += dy * w
                out[i, 0] = ax
                out[i, 1] = ay

        @numba.njit(parallel=True, cache=False)
        def step(X, c1, c2, c3, dt, vx, vy, out):
            # One kinematic step x + dt (v_cmd - g), fused into the same prange loop.
            n = X.shape[0]
            inv = 1.0 / c3
            for i in numba.prange(n):
                xi = X[i, 0]
                yi = X[i, 1]
                ax = 0.0
                ay = 0.0
                for j in range(n):
                    dx = xi - X[j, 0]
                    dy = yi - X[j, 1]
                    w = c1 - c2 * math.exp(-(dx * dx + dy * dy) * inv)
                    ax += dx * w
                    ay += dy * w
                out[i, 0] = xi + dt * (vx - ax)
                out[i, 1] = yi + dt * (vy - ay)

        _NUMBA["grad"] = grad
        _NUMBA["step"] = step
    return _NUMBA


def gradient_numba(X, c1, c2, c3, out=None):
    """numba ``@njit(parallel=True)``: ``prange`` over i, scalar ``math.exp``.

    Raises ImportError without numba; the first call compiles (a few seconds).
    """
    k = _numba_kernels()
    X = np.ascontiguousarray(X, dtype=np.float64)
    if out is None:
        out = np.empty_like(X)
    k["grad"](X, float(c1), float(c2), float(c3), out)
    return out


def step_numba(X, c1, c2, c3, dt, v_cmd, out):
    """One kinematic step ``out = X + dt (v_cmd - g(X))`` in one numba parallel loop."""
    k = _numba_kernels()
    k["step"](X, float(c1), float(c2), float(c3), float(dt), float(v_cmd[0]), float(v_cmd[1]), out)
    return out


# --------------------------------------------------------------------------------------
# The closed loop


def swarm_gradient_and_rate(X, Vel, c1, c2, c3):
    """grad_i J and its exact time derivative (NOTES.md) along the velocities ``Vel``.

    d/dt grad_i J = sum_j [(v_i - v_j) g_ij + (x_i - x_j) (2 c2/c3) e_ij ((x_i - x_j).(v_i - v_j))]
    with e_ij = exp(-r_ij^2/c3) and g_ij = c1 - c2 e_ij. The j = i terms are exactly 0.
    """
    dx = np.subtract.outer(X[:, 0], X[:, 0])
    dy = np.subtract.outer(X[:, 1], X[:, 1])
    dvx = np.subtract.outer(Vel[:, 0], Vel[:, 0])
    dvy = np.subtract.outer(Vel[:, 1], Vel[:, 1])
    e = np.exp(-(dx * dx + dy * dy) / c3)
    g = c1 - c2 * e
    q = (2.0 * c2 / c3) * e * (dx * dvx + dy * dvy)
    grad = np.stack([(dx * g).sum(1), (dy * g).sum(1)], axis=1)
    rate = np.stack([(dvx * g + dx * q).sum(1), (dvy * g + dy * q).sum(1)], axis=1)
    return grad, rate


def circle_gradient(P, centers, radii, eta, rho0):
    """grad J_obs of eq. (33) summed over circles: -eta (1/rho - 1/rho0)/rho^2 n_hat, rho <= rho0.

    rho = max(|p - c| - R, 0) is the distance to the disc, n_hat the outward radial unit
    vector ((1, 0) at the very centre); rho is floored at 0.01 rho0, so a UAV on or
    inside the disc still gets a finite outward push.
    """
    P = np.asarray(P, dtype=np.float64)
    out = np.zeros_like(P)
    if len(radii) == 0:
        return out
    dx = P[:, 0:1] - centers[None, :, 0]
    dy = P[:, 1:2] - centers[None, :, 1]
    r = np.hypot(dx, dy)
    rho = np.maximum(r - radii[None, :], 0.0)
    rr = np.maximum(rho, KHATIB_FLOOR * rho0[None, :])
    push = np.where(
        rho <= rho0[None, :], eta[None, :] * (1.0 / rr - 1.0 / rho0[None, :]) / rr**2, 0.0
    )
    inside_centre = r <= 0.0
    nx = np.divide(dx, r, out=np.ones_like(r), where=~inside_centre)
    ny = np.divide(dy, r, out=np.zeros_like(r), where=~inside_centre)
    out[:, 0] = -(push * nx).sum(1)
    out[:, 1] = -(push * ny).sum(1)
    return out


@dataclass
class Frames:
    """What :class:`ClosedLoopNumpy` records each step (same names as ``recorded()``)."""

    t: list = field(default_factory=list)
    positions: list = field(default_factory=list)
    velocities: list = field(default_factory=list)
    speeds: list = field(default_factory=list)
    headings: list = field(default_factory=list)
    controls: list = field(default_factory=list)
    sliding: list = field(default_factory=list)
    sgc: list = field(default_factory=list)
    reference: list = field(default_factory=list)

    def arrays(self):
        """The frames stacked into numpy arrays."""
        return {k: np.array(v) for k, v in self.__dict__.items()}


class ClosedLoopNumpy:
    """Point-mass UAVs (eq. 10) under the "equivalent" SMC law with sat(s/phi) switching.

    One step at t = k dt, in the order of the Rust stepper:
    observe grad(J_swarm + J_obs) at t -> SGC command -> control -> record -> integrate.

    - sliding surface (eq. 15): s = v + grad(J_swarm + J_obs) - xdot_cmd, v = V (cos psi, sin psi);
    - control (NOTES.md's corrected eq. 22, equivalent gain):
      u = T(psi)^T (xddot_cmd - FF - (fbar + eps) sat(s/phi)), fbar = hypot(A1, A2),
      FF = exact d/dt grad J_swarm + exact d/dt grad J_obs (the circle Hessian times v);
      then |u1| <= u1_max, |u2| <= u2_max;
    - eq. (10) by RK4 with u held over the step and f_k = A_k sin(w_k t + phase_k) at each
      stage time; V's derivative is zeroed at a bound when it points outward, V is
      clamped to [v_min, v_max] after the step, psi is wrapped to (-pi, pi].

    ``guidance``: ``{"kind": "constant", "v": [vx, vy], "origin": [x, y]}`` (xddot_cmd = 0),
    or ``{"kind": "path", "waypoints": [a, b], "speed": v, "gain": k}`` for a straight
    segment: the virtual target p_ref = a + v t t_hat (held at b after the end),
    xdot_cmd = v t_hat + k (p_ref - x_sgc), xddot_cmd = k (v t_hat - v_sgc); an optional
    ``"max_correction": c`` caps the correction at |k (p_ref - x_sgc)| <= c (xddot_cmd is
    then the exact derivative of c e/|e|, e = p_ref - x_sgc).
    ``circles``: rows (cx, cy, R, eta, rho0).
    """

    def __init__(
        self,
        positions,
        speeds,
        headings,
        *,
        c1,
        c2,
        c3,
        dt,
        v_min,
        v_max,
        u1_max,
        u2_max,
        f_amplitude,
        f_omega,
        phases,
        boundary_layer,
        epsilon,
        guidance,
        circles=(),
        record=True,
    ):
        self.X = np.array(positions, dtype=np.float64).reshape(-1, 2)
        n = self.X.shape[0]
        self.V = np.array(speeds, dtype=np.float64).reshape(n)
        self.psi = np.array(headings, dtype=np.float64).reshape(n)
        self.c1, self.c2, self.c3 = float(c1), float(c2), float(c3)
        self.dt = float(dt)
        self.v_min, self.v_max = float(v_min), float(v_max)
        self.u_max = np.array([u1_max, u2_max], dtype=np.float64)
        self.A = np.array(f_amplitude, dtype=np.float64)
        self.w = np.array(f_omega, dtype=np.float64)
        self.phases = np.array(phases, dtype=np.float64).reshape(n, 2)
        self.phi = float(boundary_layer)
        self.u0 = math.hypot(self.A[0], self.A[1]) + float(epsilon)
        c = np.array(circles, dtype=np.float64).reshape(-1, 5)
        self.centers, self.radii, self.eta, self.rho0 = c[:, 0:2], c[:, 2], c[:, 3], c[:, 4]
        kind = guidance["kind"]
        if kind == "constant":
            self._guide = (
                "constant",
                np.array(guidance["v"], float),
                np.array(guidance["origin"], float),
            )
        elif kind == "path":
            wp = np.array(guidance["waypoints"], dtype=np.float64)
            if wp.shape != (2, 2):
                raise ValueError("ClosedLoopNumpy supports a straight path of two waypoints")
            a, b = wp
            length = math.hypot(*(b - a))
            self._guide = (
                "line",
                a,
                b,
                (b - a) / length,
                length,
                float(guidance["speed"]),
                float(guidance["gain"]),
                float(guidance.get("max_correction", math.inf)),
            )
        else:
            raise ValueError(f"unsupported guidance {kind!r}")
        self.k = 0
        self.record = record
        self.frames = Frames()

    @classmethod
    def from_config(cls, cfg, record=True):
        """Builds the reference from a ``swarmsmc._core.Simulator`` configuration dict.

        Only what the reference implements is accepted: point-mass, RK4, the equivalent
        gain with sat switching, a uniform c2, known circles and constant or two-point
        path guidance.
        """
        checks = {
            "model": "point-mass",
            "integrator": "rk4",
            "gain": "equivalent",
            "switching": "sat",
        }
        for key, want in checks.items():
            if cfg[key] != want:
                raise ValueError(f"ClosedLoopNumpy needs {key} = {want!r}, got {cfg[key]!r}")
        if cfg.get("formation") is not None or cfg.get("failures"):
            raise ValueError("ClosedLoopNumpy supports neither formations nor failures")
        circles = []
        for o in cfg["obstacles"]:
            s = o["shape"]
            if type(s).__name__ != "Circle" or o.get("appear_at") is not None:
                raise ValueError("ClosedLoopNumpy supports known circles only")
            circles.append((s.center[0], s.center[1], s.radius, o["eta"], o["influence"]))
        return cls(
            cfg["positions"],
            cfg["speeds"],
            cfg["headings"],
            c1=cfg["c1"],
            c2=cfg["c2"],
            c3=cfg["c3"],
            dt=cfg["dt"],
            v_min=cfg["v_min"],
            v_max=cfg["v_max"],
            u1_max=cfg["u1_max"],
            u2_max=cfg["u2_max"],
            f_amplitude=cfg["f_amplitude"],
            f_omega=cfg["f_omega"],
            phases=cfg["phases"],
            boundary_layer=cfg["boundary_layer"],
            epsilon=cfg["epsilon"],
            guidance=cfg["guidance"],
            circles=circles,
            record=record,
        )

    @property
    def time(self):
        """Simulated time, s (k dt, not a running sum)."""
        return self.k * self.dt

    # ----------------------------------------------------------------------------------
    def obstacle_gradient(self, P):
        """grad J_obs at the points P (N, 2)."""
        return circle_gradient(P, self.centers, self.radii, self.eta, self.rho0)

    def obstacle_rate(self, P, Vel):
        """d/dt grad J_obs = H v, with the Hessian of J(rho(x)) for circles written out:
        grad J = J'(rho) n and H = J''(rho) n n^T + J'(rho) (I - n n^T) / |x - c|, where
        rho = |x - c| - R and n = (x - c)/|x - c|. Below the floor J' is held, so J'' = 0.
        (Derived here for circles; the Rust uses a curvature formula for every shape.)"""
        out = np.zeros_like(P)
        for c, r, eta, rho0 in zip(self.centers, self.radii, self.eta, self.rho0, strict=True):
            d = P - c
            dist = np.hypot(d[:, 0], d[:, 1])
            n = d / np.where(dist > 0, dist, 1.0)[:, None]
            rho = dist - r
            floor = KHATIB_FLOOR * rho0
            rf = np.maximum(rho, floor)
            near = rho <= rho0
            # J'(rho) = -eta (1/rho - 1/rho0) / rho^2
            # J''(rho) = eta (1/rho^4 + 2 (1/rho - 1/rho0) / rho^3)
            jp = np.where(near, -eta * (1.0 / rf - 1.0 / rho0) / rf**2, 0.0)
            jpp = np.where(
                near & (rho >= floor),
                eta * (1.0 / rf**4 + 2.0 * (1.0 / rf - 1.0 / rho0) / rf**3),
                0.0,
            )
            vn = np.einsum("ij,ij->i", Vel, n)
            tang = Vel - vn[:, None] * n
            out += (
                jpp[:, None] * vn[:, None] * n
                + (jp / np.where(dist > 0, dist, 1.0))[:, None] * tang
            )
        return out

    def command(self, t, sgc, vsgc):
        """(p_ref, xdot_cmd, xddot_cmd) of the SGC guidance at time t."""
        gd = self._guide
        if gd[0] == "constant":
            _, v, origin = gd
            return origin + v * t, v.copy(), np.zeros(2)
        _, a, b, that, length, speed, gain, cap = gd
        s = speed * t
        if s < length:
            p_ref = a + s * that
            vf = speed * that
        else:
            p_ref = b.copy()
            vf = np.zeros(2)
        e = p_ref - sgc  # tracking error, and its rate while the target moves at vf
        ed = vf - vsgc
        dist = math.hypot(e[0], e[1])
        if gain * dist <= cap or dist == 0.0:
            return p_ref, vf + gain * e, gain * ed
        # capped correction cap * e/|e|; d/dt (e/|e|) = (I - e_hat e_hat^T) ed / |e|
        eh = e / dist
        return p_ref, vf + cap * eh, (cap / dist) * (ed - (eh @ ed) * eh)

    def _control(self):
        t = self.time
        c, sn = np.cos(self.psi), np.sin(self.psi)
        vel = np.stack([self.V * c, self.V * sn], axis=1)
        g_sw, ff_sw = swarm_gradient_and_rate(self.X, vel, self.c1, self.c2, self.c3)
        grad = g_sw + self.obstacle_gradient(self.X)
        ff = ff_sw + self.obstacle_rate(self.X, vel)
        sgc = self.X.mean(0)
        vsgc = vel.mean(0)
        p_ref, xd, xdd = self.command(t, sgc, vsgc)
        s = vel + grad - xd
        w = xdd - ff - self.u0 * np.clip(s / self.phi, -1.0, 1.0)
        # u = T(psi)^T w, T(psi) = [[c, -s], [s, c]]
        u = np.stack([c * w[:, 0] + sn * w[:, 1], -sn * w[:, 0] + c * w[:, 1]], axis=1)
        u = np.clip(u, -self.u_max, self.u_max)
        if self.record:
            f = self.frames
            f.t.append(t)
            f.positions.append(self.X.copy())
            f.velocities.append(vel)
            f.speeds.append(self.V.copy())
            f.headings.append(self.psi.copy())
            f.controls.append(u)
            f.sliding.append(s)
            f.sgc.append(sgc)
            f.reference.append(p_ref)
        return u

    def _deriv(self, x, y, V, psi, u, t):
        f = self.A * np.sin(self.w * t + self.phases)  # (N, 2)
        vd = u[:, 0] - f[:, 0]
        held = ((V >= self.v_max) & (vd > 0.0)) | ((V <= self.v_min) & (vd < 0.0))
        vd = np.where(held, 0.0, vd)
        return V * np.cos(psi), V * np.sin(psi), vd, (u[:, 1] - f[:, 1]) / V

    def _integrate(self, u):
        t, dt = self.time, self.dt
        s0 = (self.X[:, 0], self.X[:, 1], self.V, self.psi)
        k1 = self._deriv(*s0, u, t)
        s1 = tuple(a + 0.5 * dt * d for a, d in zip(s0, k1, strict=True))
        k2 = self._deriv(*s1, u, t + 0.5 * dt)
        s2 = tuple(a + 0.5 * dt * d for a, d in zip(s0, k2, strict=True))
        k3 = self._deriv(*s2, u, t + 0.5 * dt)
        s3 = tuple(a + dt * d for a, d in zip(s0, k3, strict=True))
        k4 = self._deriv(*s3, u, t + dt)
        new = [
            a + dt * ((d1 + 2.0 * d2 + 2.0 * d3 + d4) / 6.0)
            for a, d1, d2, d3, d4 in zip(s0, k1, k2, k3, k4, strict=True)
        ]
        self.X = np.stack([new[0], new[1]], axis=1)
        self.V = np.clip(new[2], self.v_min, self.v_max)
        psi = new[3]
        out = (psi > math.pi) | (psi <= -math.pi)
        if out.any():
            # to (-pi, pi]: pi - ((pi - psi) mod 2 pi), only where a wrap is needed
            psi = np.where(out, math.pi - np.mod(math.pi - psi, 2.0 * math.pi), psi)
        self.psi = psi
        self.k += 1

    def step(self, n=1):
        """n full steps: observe, control, record, integrate."""
        for _ in range(n):
            self._integrate(self._control())

    def run(self, n):
        """n steps, then the final frame (observe, control and record at t = n dt)."""
        self.step(n)
        self._control()
        return self.frames.arrays() if self.record else None


# --------------------------------------------------------------------------------------
# A shared scenario: UAVs on a 100 ft grid flying a straight path along +x


def spacing_c2(delta, c1, c3):
    """c2 from eq. (7): pairs settle at delta."""
    return c1 * math.exp(delta * delta / c3)


def straight_line_config(
    n,
    circles=(),
    duration=20.0,
    dt=0.01,
    seed=0,
    spacing=100.0,
    speed=200.0,
    path_length=200_000.0,
    record_every=1,
    max_correction=50.0,
):
    """A ``_core.Simulator`` config: n UAVs on a ``spacing`` grid heading along +x.

    ``circles`` rows are (cx, cy, R, eta, rho0). Phases, speeds (+-10 %) and headings
    (+-0.2 rad) are seeded; the straight path starts at the initial SGC.
    """
    import swarmsmc as sw

    rng = np.random.default_rng(seed)
    cols = math.ceil(math.sqrt(n))
    idx = np.arange(n)
    X = np.stack([(idx % cols) * spacing, (idx // cols) * spacing], axis=1).astype(float)
    X -= X.mean(0)
    c1, c3 = 0.01, 2000.0
    start = X.mean(0)
    return {
        "model": "point-mass",
        "integrator": "rk4",
        "dt": dt,
        "duration": duration,
        "record_every": record_every,
        "positions": X,
        "speeds": speed * (1.0 + 0.1 * rng.uniform(-1, 1, n)),
        "headings": 0.2 * rng.uniform(-1, 1, n),
        "c1": c1,
        "c2": spacing_c2(spacing, c1, c3),
        "c3": c3,
        "formation": None,
        "v_min": 100.0,
        "v_max": 300.0,
        "u1_max": 1.5 * G,
        "u2_max": 3.0 * G,
        "f_amplitude": [0.1, 0.1],
        "f_omega": [0.2, 0.2],
        "phases": rng.uniform(0.0, 2.0 * math.pi, (n, 2)),
        "gain": "equivalent",
        "switching": "sat",
        "boundary_layer": 5.0,
        "epsilon": 20.0,
        "guidance": {
            "kind": "path",
            "waypoints": np.array([start, start + [path_length, 0.0]]),
            "turn_radius": 800.0,
            "speed": speed,
            "gain": 0.2,
            "max_correction": max_correction,
        },
        "goal": None,
        "goal_tolerance": 500.0,
        "obstacles": [
            {
                "shape": sw.Circle((cx, cy), r),
                "eta": eta,
                "influence": rho0,
                "appear_at": None,
                "detect_range": None,
                "reshape": False,
            }
            for cx, cy, r, eta, rho0 in circles
        ],
        "failures": [],
        "collision_distance": 1.0,
        "near_miss_distance": 25.0,
        "events": [],
        # The paper's information: every UAV knows every other and the SGC exactly.
        "seed": 0,
        "sensing": {},
        "communication": {},
        "zones": [],
        # No safety filter: the paper's law as it is.
        "safety": {},
    }
