"""Layout constants shared by the assembly (Python) and the compiled kernel (numba).

The assembled model is two flat arrays: an int64 "program" `ip` and a float64 parameter block `fp`,
and the kernel works in one float64 scratch array `work`, whose regions are named below.
Keeping the layout in one place lets both sides agree without passing dozens of arrays.
"""

from numba import njit

# ---- ip header
H_NNODE, H_NFREE, H_NEXTRA, H_NELEM, H_NMOTION, H_NTORQUE = 0, 1, 2, 3, 4, 5
H_NODE_OFF, H_ELEM_OFF, H_MOTION_OFF, H_TORQUE_OFF, H_NPASS1, H_NSTATE = 6, 7, 8, 9, 10, 11
H_NCOULOMB0 = 12  # first constraint element (Karnopp friction, rigid contact); LuGre/Jenkins before
H_NCPVA = 13  # number of centrifugal pendulums (0: no added inertia anywhere, the kernel skips it)
IP_HEADER = 14

# ---- fp header
F_OMEGA0, F_ALPHA, F_THETA0, F_NODE_OFF = 0, 1, 2, 3
F_CENTRIFUGAL_ABS = 4  # 1: friction normal forces from the node's absolute speed (Model.centrifugal)
FP_HEADER = 5

NODE_ISTRIDE = 2  # [free index or -1, motion index or -1]
NODE_FSTRIDE = 2  # [J, ratio]
ELEM_ISTRIDE = 6  # [type, a, b, c, foff, soff]
MOTION_ISTRIDE = 3  # [node, n components, foff]
TORQUE_ISTRIDE = 3  # [type, node, foff]

# ---- element types (pass 1: no dependence on other torques; pass 2: friction)
ET_SPRING, ET_STAGED, ET_CONTACT, ET_ENDSTOP, ET_BACKLASH, ET_TABLE = 1, 2, 3, 4, 5, 6
ET_ARCEND, ET_VISCOUS, ET_FRACTIONAL, ET_CARDAN, ET_ABSORBER = 7, 8, 9, 10, 11
ET_CPVA = 12  # elements.CentrifugalPendulum: states s, ṡ at soff; adds inertia to node a
ET_POLY = 13  # elements.PolynomialSpring: fp record [ratio, k1, k2, k3]
ET_COULOMB, ET_LUGRE, ET_JENKINS, ET_RIGID = 20, 21, 22, 23
FIRST_PASS2_TYPE = 20

# ---- centrifugal pendulum paths (fp record: [ratio, path, m, r0, n, s_max, c, F_c, v_c, k_stop, c_stop])
CP_CIRCULAR, CP_EPICYCLOID = 1, 2

# ---- motion component kinds
MC_HARMONIC, MC_ORDER, MC_CARDAN, MC_SERIES = 1, 2, 3, 4

# ---- torque excitation kinds
TQ_CONST, TQ_ORDERS, TQ_SPEEDLOAD, TQ_SPEEDCTRL, TQ_SERIES, TQ_ENGINE = 1, 2, 3, 4, 5, 6
TQ_ENGINE_START = 7
TQ_HARMONIC = 8  # excitations.HarmonicTorque: fp record [mean, amplitude, frequency [Hz], phase]   # excitations.StartingEngine: engine series by part + starter, governor, friction

# ---- integrator status codes
ST_OK, ST_MAXSTEPS, ST_DIVERGED, ST_STEPSIZE = 0, 2, 3, 4

# ---- stats vector of the integrators
S_NSTEP, S_NREJ, S_NFEV, S_NJAC, S_T, S_H, S_BADSTATE, S_NEVENT, S_NLOG, S_NCHATTER = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
# rigid-contact impacts (kernel.apply_impacts), summed over the integration: the energy the impacts
# dissipate, Σ p·(δ̇⁻ + δ̇⁺)/2 [J], the work of the impulses that prescribed nodes (actuators) and the
# ground deliver, Σ p_i·φ̇_i in the rotating frame [J], and the number of impacts
S_IMPACT_LOSS, S_IMPULSE_WORK, S_NIMPACT = 10, 11, 12
N_STATS = 13


NODE_SCRATCH = 10  # floats of constraint-solver scratch per node (ground included)

# ---- the work array: named regions, in order (per node: nn floats, per element: ne floats)
#   node angle φ, node speed φ̇ (deviation), node acceleration φ̈, node torque       4 × nn
#   element torque T, twist δ, twist rate δ̇, aux (friction capacity / impulse), flag 5 × ne
#   constraint-solver scratch                                           NODE_SCRATCH × (nn + 1)
#   element constraint status, tree tag, lock                                        3 × ne
#   node added inertia (centrifugal pendulums)                                         nn
#   "violation" flag, "freeze" flag                                                     2
# Every offset is a function of (nn, ne), compiled so that the kernel and the integrators use the
# same definitions as the assembly and the analyses (the functions are callable from Python too).


@njit(cache=True, inline="always")
def node_angle_offset(nn, ne):
    return 0


@njit(cache=True, inline="always")
def node_speed_offset(nn, ne):
    return nn


@njit(cache=True, inline="always")
def node_acc_offset(nn, ne):
    return 2 * nn


@njit(cache=True, inline="always")
def node_torque_offset(nn, ne):
    return 3 * nn


@njit(cache=True, inline="always")
def elem_torque_offset(nn, ne):
    return 4 * nn


@njit(cache=True, inline="always")
def twist_offset(nn, ne):
    return 4 * nn + ne


@njit(cache=True, inline="always")
def twist_rate_offset(nn, ne):
    return 4 * nn + 2 * ne


@njit(cache=True, inline="always")
def aux_offset(nn, ne):
    """Per element: the friction capacity in rhs, the impulse in apply_impacts."""
    return 4 * nn + 3 * ne


@njit(cache=True, inline="always")
def flag_offset(nn, ne):
    return 4 * nn + 4 * ne


@njit(cache=True, inline="always")
def scratch_offset(nn, ne):
    """NODE_SCRATCH blocks of nn + 1 floats (ground last) for the constraint and impact solvers."""
    return 4 * nn + 5 * ne


@njit(cache=True, inline="always")
def status_offset(nn, ne):
    """Per element its constraint status (kernel._constraints)."""
    return scratch_offset(nn, ne) + NODE_SCRATCH * (nn + 1)


@njit(cache=True, inline="always")
def tag_offset(nn, ne):
    """Per element its spanning-tree tag (kernel._constraints, kernel.apply_impacts)."""
    return status_offset(nn, ne) + ne


@njit(cache=True, inline="always")
def lock_offset(nn, ne):
    """Per element the mode locked for the current step (kernel.apply_locks)."""
    return status_offset(nn, ne) + 2 * ne


@njit(cache=True, inline="always")
def added_inertia_offset(nn, ne):
    """Per node the inertia the centrifugal pendulums add to it at this state, m·G'²/4 [kg·m²]."""
    return lock_offset(nn, ne) + ne


@njit(cache=True, inline="always")
def violation_offset(nn, ne):
    """The "violation" flag (see work_size)."""
    return added_inertia_offset(nn, ne) + nn


@njit(cache=True, inline="always")
def freeze_offset(nn, ne):
    """The "freeze" flag (see work_size), the last float of the work array."""
    return violation_offset(nn, ne) + 1


@njit(cache=True, inline="always")
def work_size(nn, ne):
    """Scratch floats the kernel needs: node φ, φ̇, φ̈, torque; element T, δ, δ̇, aux, flag; the
    constraint solver's scratch (NODE_SCRATCH per node incl. ground); per element its constraint
    status, tree tag and lock (1 = a rigid contact that was open at the start of the step may not
    close inside it: the integrator handles the closing as an impact event); per node the inertia
    centrifugal pendulums add to it (written only when the model has some); then the "violation"
    flag (set by a locked evaluation whose state would leave a locked mode: the integrator then checks
    the natural modes there) and last the "freeze" flag (1 = reuse the constraint modes of the
    previous call, for Jacobians)."""
    return freeze_offset(nn, ne) + 1


def work_regions(nn: int, ne: int) -> list[tuple[str, int, int]]:
    """(name, offset, length) of every region of the work array, in order (for tests and docs)."""
    per_node = ("node_angle", "node_speed", "node_acc", "node_torque")
    per_elem = ("elem_torque", "twist", "twist_rate", "aux", "flag")
    fns = {n: globals()[f"{n}_offset"] for n in per_node + per_elem}
    out = [(n, int(fns[n](nn, ne)), nn) for n in per_node] + [(n, int(fns[n](nn, ne)), ne) for n in per_elem]
    out += [
        ("scratch", int(scratch_offset(nn, ne)), NODE_SCRATCH * (nn + 1)),
        ("status", int(status_offset(nn, ne)), ne),
        ("tag", int(tag_offset(nn, ne)), ne),
        ("lock", int(lock_offset(nn, ne)), ne),
        ("added_inertia", int(added_inertia_offset(nn, ne)), nn),
        ("violation", int(violation_offset(nn, ne)), 1),
        ("freeze", int(freeze_offset(nn, ne)), 1),
    ]
    return out
