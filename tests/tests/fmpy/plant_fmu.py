"""The plant's FMU under FMPy, an independent FMI 3.0 importer (tests/tests/plant_fmu.rs runs it;
tests/MEASUREMENTS.md's figures come from `measure`).

    python plant_fmu.py check PLANT.fmu BAKED.fmu PARAMS.json OUT.json
    python plant_fmu.py errors PLANT.fmu
    python plant_fmu.py measure PLANT.fmu AMPLITUDE_NM PHASE_DEG

`check` writes the load-cell force's RMS about its mean over whole periods after settling (as
`plant simulate` measures it) for each case, the FMU stepped as the plant ticks (and once by
FMPy's `simulate_fmu`, whose step sizes differ in the last bits); `errors` prints what a NaN input, a parameter out of
range and an unknown excitation give; `measure` prints the force at a torque phasor and the
simulation's real-time factor.
"""

import json
import shutil
import sys
import time

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

SETTLE_S, MEASURE_S, STOP_S = 1.5, 1.0, 2.5


def inputs(step, torque=None, position=None):
    """The input signals at each communication point, as FMPy takes them."""
    t = np.arange(0.0, STOP_S + step / 2, step)
    columns = [("time", t), ("torque_demand_nm", torque(t) if torque else np.ones_like(t))]
    if position:
        columns.append(("test_machine_position_input_m", position(t)))
    return np.array(list(zip(*[c for _, c in columns])), dtype=[(n, np.float64) for n, _ in columns])


def simulate(fmu, step, start_values=None, torque=None, position=None, debug_logging=False):
    """FMPy's own simulation to STOP_S (its communication points are multiples of `step`, so its
    step sizes differ from `step` in the last bits)."""
    return simulate_fmu(fmu, stop_time=STOP_S, step_size=step, output_interval=step,
                        start_values=start_values or {}, input=inputs(step, torque, position),
                        output=["load_cell_force_n", "flags"], debug_logging=debug_logging)


def run(fmu, step, start_values=None, torque=None, position=None):
    """The FMU stepped by FMPy's FMI 3.0 API to STOP_S, each step exactly `step` long and the
    time summed step by step, as `plant simulate` ticks; `torque(t)` and `position(t)` the
    inputs (the torque 1 N·m when not given). The force at t = 0, then at each step's end."""
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(fmu)
    s = FMU3Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="plant")
    try:
        s.instantiate()
        for name, value in (start_values or {}).items():
            if isinstance(value, str):
                s.setString([vr[name]], [value])
            else:
                s.setFloat64([vr[name]], [float(value)])
        s.enterInitializationMode()
        s.exitInitializationMode()
        n, t = round(STOP_S / step), 0.0
        force = np.empty(n + 1)
        force[0] = s.getFloat64([vr["load_cell_force_n"]])[0]
        for k in range(n):
            s.setFloat64([vr["torque_demand_nm"]], [torque(t) if torque else 1.0])
            if position:
                s.setFloat64([vr["test_machine_position_input_m"]], [position(t)])
            s.doStep(t, step)
            force[k + 1] = s.getFloat64([vr["load_cell_force_n"]])[0]
            t += step
        s.terminate()
    finally:
        s.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)
    return {"load_cell_force_n": force}


def rms(result, step):
    """RMS about its mean of the force at the ends of the steps in (SETTLE_S, SETTLE_S + MEASURE_S]."""
    first, n = round(SETTLE_S / step) + 1, round(MEASURE_S / step)
    f = result["load_cell_force_n"][first:first + n]
    assert len(f) == n, (len(f), n)
    return float(np.std(f))


def check(plant, baked, params_json, out):
    for fmu in (plant, baked):
        problems = validate_fmu(fmu)
        assert not problems, problems
    figures = {"validated": True}
    figures["paper_point"] = rms(run(plant, 1e-4), 1e-4)
    figures["paper_point_simulate_fmu"] = rms(simulate(plant, 1e-4), 1e-4)
    figures["paper_point_step_10x"] = rms(run(plant, 1e-3), 1e-3)
    x = lambda t: 0.18e-3 * np.sin(2 * np.pi * 20.0 * t)  # noqa: E731
    figures["paper_point_position_input"] = rms(run(plant, 1e-4, {"excitation": "input"}, position=x), 1e-4)
    second = {"freq_hz": 25.0, "amplitude_mm": 0.12}
    figures["second_point_baked"] = rms(run(baked, 1e-4, second), 1e-4)
    with open(params_json) as f:
        changed = json.load(f)
    figures["second_point_set"] = rms(run(plant, 1e-4, {**second, **changed}), 1e-4)
    with open(out, "w") as f:
        json.dump(figures, f)


def errors(plant):
    cases = {
        "nan_input": dict(torque=lambda t: np.where(t > 0.01, np.nan, 1.0)),
        "area_out_of_range": dict(start_values={"cylinder.area_m2": -1.0}),
        "unknown_excitation": dict(start_values={"excitation": "square"}),
    }
    for name, kwargs in cases.items():
        try:
            simulate(plant, 1e-4, debug_logging=True, **kwargs)  # the FMU's log printed
            print(name, "ran")
        except Exception as e:  # FMPy raises on an fmi3Error status
            print(name, "error:", e)


def measure(plant, amplitude_nm, phase_deg):
    w = 2 * np.pi * 20.0
    torque = lambda t: 1.0 + amplitude_nm * np.sin(w * t + np.radians(phase_deg))
    began = time.perf_counter()
    r = run(plant, 1e-4, torque=torque)
    took = time.perf_counter() - began
    print(json.dumps({"net_force_rms_n": rms(r, 1e-4), "wall_s": took, "real_time_factor": STOP_S / took}))


if __name__ == "__main__":
    what, args = sys.argv[1], sys.argv[2:]
    {"check": check, "errors": errors, "measure": lambda p, a, ph: measure(p, float(a), float(ph))}[what](*args)
