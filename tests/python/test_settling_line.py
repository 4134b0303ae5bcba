"""The log line of a settled layer: its time, slip and pressure with units,
never the pressure history settle() also returns (thousands of numbers)."""
from gouge.protocols.settle import settling_line


def test_the_line_says_what_settled_and_leaves_the_history_out():
    history = {"time_t0": [0.0, 50.0, 100.0] * 500, "top_pressure_E": [1.25e-4] * 1500}
    line = settling_line({"settled": True, "settle_time_t0": 3801.2, "settle_slip_d": 3.4031,
                          "top_pressure_excess_E": 6.17e-9, "history": history})
    assert line == ("settled at the starting loads after 3801 t0: slip 3.4 d̄, "
                    "top pressure 6.17e-09 E from P_inj")
    gave_up = settling_line({"settled": False, "settle_time_t0": 8000.0, "settle_slip_d": 0.0,
                             "top_pressure_excess_E": -0.002, "history": history})
    assert gave_up.startswith("not settled (gave up) at the starting loads after 8000 t0")
