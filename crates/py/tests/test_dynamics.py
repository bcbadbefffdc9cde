"""The package's dynamics against Pinocchio's committed outputs (fixtures/pinocchio, written
by scripts/pinocchio_fixtures.py with Pinocchio 4.1.0), against the command line's
`sacm dynamics`, and one state against a batch."""

import json
import subprocess

import numpy as np
import pytest

import sacm

CASES = [
    "kinova_j2s6s200", "panda", "panda_locked", "thesis_arm_4_79", "thesis_arm_4_81",
    "thesis_arm_5_40", "ur10", "ur5", "xarm7", "z1", "z1_locked",
]
# The fixtures' tolerance (crates/io/tests/pinocchio_oracle.rs): 1e-9 relative to the larger
# of 1 and the fixture's largest entry.
TOL = 1e-9


def close(ours, theirs, what):
    ours, theirs = np.asarray(ours, float), np.asarray(theirs, float)
    assert ours.shape == theirs.shape, (what, ours.shape, theirs.shape)
    scale = max(1.0, float(np.abs(theirs).max(initial=0.0)))
    err = float(np.abs(ours - theirs).max(initial=0.0)) / scale
    assert err <= TOL, f"{what}: scaled error {err:.3e}"


def model_for(case, fx, repo):
    if case.startswith("thesis_arm"):
        return sacm.Model.builtin("thesis-arm-" + case[len("thesis_arm_"):].replace("_", "."))
    return sacm.Model.from_urdf(str(repo / fx["source"]), lock=fx["locked"] or None)


@pytest.mark.parametrize("case", CASES)
def test_every_quantity_matches_pinocchio(case, repo):
    fx = json.load(open(repo / "fixtures" / "pinocchio" / f"{case}.json"))
    m = model_for(case, fx, repo)
    assert m.joint_names == fx["joints"]
    close(m.parameters, np.concatenate(fx["parameters"]), "parameters")
    for k, s in enumerate(fx["states"]):
        q, qd, qdd = s["q"], s["qd"], s["qdd"]
        close(m.rnea(q, qd, qdd), s["tau"], f"{case} rnea {k}")
        close(m.gravity(q), s["gravity"], f"{case} gravity {k}")
        close(m.nonlinear_effects(q, qd), s["nonlinear_effects"], f"{case} nle {k}")
        close(m.aba(q, qd, s["tau_in"]), s["qdd_forward"], f"{case} aba {k}")
        close(m.crba(q), s["mass_matrix"], f"{case} crba {k}")
        close(m.coriolis(q, qd), s["coriolis_matrix"], f"{case} coriolis {k}")
        close(m.regressor(q, qd, qdd), s["regressor"], f"{case} regressor {k}")
        close(m.kinetic_energy(q, qd), s["kinetic_energy"], f"{case} kinetic {k}")
        close(m.potential_energy(q), s["potential_energy"], f"{case} potential {k}")
        last = m.body_names[-1]
        if last in m.frame_names:
            close(m.fk(q, frame=last)[:3, 3], s["joint_positions"][-1], f"{case} fk {k}")
            close(m.fk(q, frame=last)[:3, :3], s["joint_rotations"][-1], f"{case} fk rot {k}")
            close(m.jacobian(q, frame=last), s["jacobian_last"], f"{case} jacobian {k}")


def states(n, count, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-1, 1, (count, n)), rng.uniform(-1, 1, (count, n)),
            rng.uniform(-1, 1, (count, n)))


@pytest.mark.parametrize("name", ["thesis-arm", "puma560", "models/urdf/panda/panda.urdf",
                                  "models/urdf/xarm7/xarm7.urdf"])
def test_a_batch_is_the_states_one_by_one_bit_for_bit(name, repo):
    # rnea, aba and the regressor run the batched recursions (four states per SIMD register,
    # a tail of 2 states here): each state is the single-state recursion's bits; a single
    # call on a built-in runs its generated kernel instead, equal to rounding (1e-12 of the
    # largest entry). The other calls run state by state.
    m = (sacm.Model.from_urdf(str(repo / name)) if name.endswith(".urdf")
         else sacm.Model.builtin(name))
    q, qd, qdd = states(m.dof, 50, 7)
    one = lambda f, *a: np.array([f(*(x[k] for x in a)) for k in range(len(a[0]))])
    kernel = m.generated_kernel is not None
    for f, args in [(m.rnea, (q, qd, qdd)), (m.crba, (q,)), (m.aba, (q, qd, qdd)),
                    (m.gravity, (q,)), (m.nonlinear_effects, (q, qd)), (m.coriolis, (q, qd)),
                    (m.regressor, (q, qd, qdd)), (m.kinetic_energy, (q, qd)),
                    (m.potential_energy, (q,)), (m.fk, (q,)), (m.jacobian, (q,))]:
        batch = f(*args)
        assert batch.shape[0] == 50
        single = one(f, *args)
        if kernel and f.__name__ in ("rnea", "aba", "regressor"):
            scale = max(1.0, float(np.abs(single).max()))
            assert float(np.abs(batch - single).max()) <= 1e-12 * scale, f.__name__
        else:
            assert np.array_equal(batch, single), f.__name__


def test_a_batch_releases_the_gil():
    """Another Python thread runs while a batch computes."""
    import threading

    m = sacm.Model.builtin("puma560")
    q, qd, qdd = states(m.dof, 300_000, 2)
    done = threading.Event()
    progress = []

    def count():
        while not done.is_set():
            progress.append(1)

    t = threading.Thread(target=count)
    t.start()
    while not progress:  # the counter runs
        pass
    before = len(progress)
    m.regressor(q, qd, qdd)
    during = len(progress) - before
    done.set()
    t.join()
    assert during > 1000, during


def test_identities_between_the_algorithms():
    m = sacm.Model.builtin("puma560")
    q, qd, qdd = states(m.dof, 20, 3)
    tau = m.rnea(q, qd, qdd)
    # M qdd + nle = rnea; aba inverts rnea; Y pi = rnea without the motor armature.
    mq = np.einsum("kij,kj->ki", m.crba(q), qdd)
    assert np.allclose(mq + m.nonlinear_effects(q, qd), tau, rtol=1e-10, atol=1e-9)
    assert np.allclose(m.aba(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
    rigid = sacm.Model.builtin("puma560-rigid")
    y = rigid.regressor(q, qd, qdd)
    assert np.allclose(y @ rigid.parameters, rigid.rnea(q, qd, qdd), rtol=1e-10, atol=1e-9)
    # C qd + g = nle, and 2 KE = qd' M qd.
    cq = np.einsum("kij,kj->ki", m.coriolis(q, qd), qd)
    assert np.allclose(cq + m.gravity(q), m.nonlinear_effects(q, qd), rtol=1e-10, atol=1e-9)
    ke = 0.5 * np.einsum("ki,kij,kj->k", qd, m.crba(q), qd)
    assert np.allclose(m.kinetic_energy(q, qd), ke, rtol=1e-10, atol=1e-12)


def test_values_are_the_command_lines(tmp_path, sacm_bin):
    m = sacm.Model.builtin("puma560")
    q, qd, qdd = states(m.dof, 4, 11)
    f = tmp_path / "states.json"
    f.write_text(json.dumps({"q": q.tolist(), "qd": qd.tolist(), "qdd": qdd.tolist(),
                             "tau": (q * 10).tolist()}))
    out = json.loads(subprocess.run([sacm_bin, "dynamics", "--model", "puma560", "--states",
                                     str(f)], check=True, capture_output=True,
                                    text=True).stdout)
    assert np.array_equal(out["model"]["parameters"], m.parameters)
    for k, s in enumerate(out["states"]):
        assert np.array_equal(s["tau"], m.rnea(q[k], qd[k], qdd[k]))
        assert np.array_equal(s["mass_matrix"], m.crba(q[k]))
        assert np.array_equal(s["coriolis_matrix"], m.coriolis(q[k], qd[k]))
        assert np.array_equal(s["regressor"], m.regressor(q[k], qd[k], qdd[k]))
        assert np.array_equal(s["qdd_forward"], m.aba(q[k], qd[k], q[k] * 10))
        assert s["kinetic_energy"] == m.kinetic_energy(q[k], qd[k])


def test_parameters_and_payloads_change_the_dynamics():
    m = sacm.Model.builtin("thesis-arm")
    q, qd, qdd = np.array([0.1, 0.4, -0.3]), np.zeros(3), np.zeros(3)
    g0 = m.gravity(q)
    m.attach_payload("box", 2.0, com=[0.1, 0.0, 0.0])
    assert m.payloads == ["box"]
    g1 = m.gravity(q)
    assert not np.allclose(g0, g1)
    # The payload is linear in the parameters: the regressor times the new vector.
    assert np.allclose(m.regressor(q, qd, qdd) @ m.parameters, g1, rtol=1e-12, atol=1e-12)
    m.detach_payload("box")
    assert np.array_equal(m.gravity(q), g0)
    pi = m.parameters.copy()
    pi[-10] *= 2.0  # the last body's mass
    m.parameters = pi
    assert np.array_equal(m.parameters, pi)


@pytest.mark.parametrize("call, message", [
    (lambda m: m.rnea([0, 0], [0, 0, 0], [0, 0, 0]), "q has shape (2,), expected (3,) or (N, 3)"),
    (lambda m: m.rnea([0, np.nan, 0], [0, 0, 0], [0, 0, 0]), "q[1] is NaN, expected a finite number"),
    (lambda m: m.crba(np.zeros((4, 3, 1))), "q has shape"),
    (lambda m: m.rnea(np.zeros((4, 3)), np.zeros(3), np.zeros(3)), "qd has shape"),
    (lambda m: m.fk([0, 0, 0], frame="nope"), "no frame named 'nope'"),
    (lambda m: setattr(m, "parameters", np.zeros(5)), "parameters has shape (5,), expected (30,)"),
    (lambda m: m.attach_payload("p", -1.0), "mass is -1"),
    (lambda m: m.attach_payload("p", 1.0, com=[0, np.nan, 0]), "com is [0.0, NaN, 0.0]"),
    (lambda m: m.attach_payload("p", 1.0, inertia=np.diag([1.0, np.inf, 1.0])), "inertia[1][1] is inf"),
    (lambda m: setattr(m, "parameters", np.full(30, np.nan)), "parameters[0] is NaN"),
    (lambda m: setattr(m, "parameters", np.ones((3, 10))), "parameters has shape (3, 10), expected (30,)"),
    (lambda m: m.rnea(None, [0, 0, 0], [0, 0, 0]), "q is None (dtype object), expected an array of real numbers"),
    (lambda m: m.rnea(np.ones(3) * 1j, [0, 0, 0], [0, 0, 0]), "expected an array of real numbers"),
    (lambda m: m.detach_payload("nothing"), "nothing"),
])
def test_bad_input_is_a_value_error_naming_it(call, message):
    m = sacm.Model.builtin("thesis-arm")
    with pytest.raises(ValueError) as e:
        call(m)
    assert message in str(e.value)


def test_misaligned_and_strided_arrays_are_read_right():
    m = sacm.Model.builtin("puma560")
    q = np.linspace(-1, 1, 6)
    raw = np.zeros(6 * 8 + 1, dtype=np.uint8)
    misaligned = np.frombuffer(raw.data, dtype=np.float64, count=6, offset=1)
    assert not misaligned.flags.aligned
    raw[1:] = np.frombuffer(q.tobytes(), dtype=np.uint8)
    assert np.array_equal(misaligned, q)
    assert np.array_equal(m.gravity(misaligned), m.gravity(q))
    strided = np.repeat(q, 2)[::2]
    assert np.array_equal(m.gravity(strided), m.gravity(q))
    assert np.array_equal(m.gravity(q.tolist()), m.gravity(q))
    batch = np.tile(q, (3, 2))[:, ::2]  # (3, 6), not contiguous
    assert np.array_equal(m.gravity(batch), m.gravity(np.ascontiguousarray(batch)))


def test_a_self_containing_configuration_is_a_value_error():
    m = sacm.Model.builtin("thesis-arm")
    d = {}
    d["a"] = d
    with pytest.raises(ValueError, match="nests deeper than"):
        sacm.Supervisor(m, detection=d)
    lst = []
    lst.append(lst)
    with pytest.raises(ValueError, match="nests deeper than"):
        sacm.PD(m, kp=lst)


def test_loading_errors_name_the_file_and_field(repo):
    with pytest.raises(ValueError, match="nope.urdf"):
        sacm.Model.from_urdf("nope.urdf")
    with pytest.raises(ValueError, match="no_such_joint"):
        sacm.Model.from_urdf(str(repo / "models/urdf/panda/panda.urdf"), lock={"no_such_joint": 0.0})
    with pytest.raises(ValueError, match="nope"):
        sacm.Model.builtin("nope")
    assert sacm.Model.from_dh(str(repo / "models/dh/puma560.toml")).dof == 6
