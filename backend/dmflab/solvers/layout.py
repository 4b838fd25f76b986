"""Layout constants shared by the assembly (Python) and the compiled kernel (numba).

The assembled model is two flat arrays: an int64 "program" `ip` and a float64 parameter block `fp`.
Keeping the layout in one place lets both sides agree without passing dozens of arrays.
"""

# ---- ip header
H_NNODE, H_NFREE, H_NEXTRA, H_NELEM, H_NMOTION, H_NTORQUE = 0, 1, 2, 3, 4, 5
H_NODE_OFF, H_ELEM_OFF, H_MOTION_OFF, H_TORQUE_OFF, H_NPASS1, H_NSTATE = 6, 7, 8, 9, 10, 11
H_NCOULOMB0 = 12   # first constraint element (Karnopp friction, rigid contact); LuGre/Jenkins before
IP_HEADER = 13

# ---- fp header
F_OMEGA0, F_ALPHA, F_THETA0, F_NODE_OFF = 0, 1, 2, 3
F_CENTRIFUGAL_ABS = 4   # 1: friction normal forces from the node's absolute speed (Model.centrifugal)
FP_HEADER = 5

NODE_ISTRIDE = 2     # [free index or -1, motion index or -1]
NODE_FSTRIDE = 2     # [J, ratio]
ELEM_ISTRIDE = 6     # [type, a, b, c, foff, soff]
MOTION_ISTRIDE = 3   # [node, n components, foff]
TORQUE_ISTRIDE = 3   # [type, node, foff]

# ---- element types (pass 1: no dependence on other torques; pass 2: friction)
ET_SPRING, ET_STAGED, ET_CONTACT, ET_ENDSTOP, ET_BACKLASH, ET_TABLE = 1, 2, 3, 4, 5, 6
ET_ARCEND, ET_VISCOUS, ET_FRACTIONAL, ET_CARDAN, ET_ABSORBER = 7, 8, 9, 10, 11
ET_COULOMB, ET_LUGRE, ET_JENKINS, ET_RIGID = 20, 21, 22, 23
FIRST_PASS2_TYPE = 20

# ---- motion component kinds
MC_HARMONIC, MC_ORDER, MC_CARDAN, MC_SERIES = 1, 2, 3, 4

# ---- torque excitation kinds
TQ_CONST, TQ_ORDERS, TQ_SPEEDLOAD, TQ_SPEEDCTRL, TQ_SERIES, TQ_ENGINE = 1, 2, 3, 4, 5, 6
TQ_ENGINE_START = 7   # excitations.StartingEngine: engine series by part + starter, governor, friction

# ---- integrator status codes
ST_OK, ST_MAXSTEPS, ST_DIVERGED, ST_STEPSIZE = 0, 2, 3, 4

# ---- stats vector of the integrators
S_NSTEP, S_NREJ, S_NFEV, S_NJAC, S_T, S_H, S_BADSTATE, S_NEVENT, S_NLOG, S_NCHATTER = 0, 1, 2, 3, 4, 5, 6, 7, 8, 9
N_STATS = 10


NODE_SCRATCH = 10   # floats of constraint-solver scratch per node (ground included)


def work_size(n_nodes: int, n_elem: int) -> int:
    """Scratch floats the kernel needs: node φ, φ̇, φ̈, torque; element T, δ, δ̇, aux, flag; the
    constraint solver's scratch (NODE_SCRATCH per node incl. ground); per element its constraint
    status, tree tag and lock (1 = a rigid contact that was open at the start of the step may not
    close inside it: the integrator handles the closing as an impact event); then the "violation"
    flag (set by a locked evaluation whose state would leave a locked mode: the integrator then checks
    the natural modes there) and last the "freeze" flag (1 = reuse the constraint modes of the
    previous call, for Jacobians)."""
    return lock_offset(n_nodes, n_elem) + n_elem + 2


def status_offset(n_nodes: int, n_elem: int) -> int:
    return 4 * n_nodes + 5 * n_elem + NODE_SCRATCH * (n_nodes + 1)


def lock_offset(n_nodes: int, n_elem: int) -> int:
    return status_offset(n_nodes, n_elem) + 2 * n_elem
