"""The communication-step table (cosim/studies/step_table.py) from a step study's run folders."""
import json

from cosim.studies import step_table


def write_run(folder, name, surface, speed, step, status="done", complete=True, **figures):
    run = folder / "runs" / name
    run.mkdir(parents=True)
    summary = {"surface": surface, "speed_command_m_per_h": speed,
               "communication_step_s": step, "status": status, "complete": complete,
               **figures}
    (run / "summary.json").write_text(json.dumps(summary))


def test_table_gives_both_peaks_the_rms_and_the_halving_of_the_default(tmp_path, capsys):
    for name, step, peak, window, rms in (("a", 0.00125, 0.30, 0.20, 0.0100),
                                          ("b", 0.0025, 0.25, 0.21, 0.0101),
                                          ("c", 0.005, 0.20, 0.20, 0.0102)):
        write_run(tmp_path, f"flat-{name}", "flat", 200.0, step, peak_az_g=peak,
                  peak_az_20ms_g=window, rms_az_g=rms)
    write_run(tmp_path, "one-b", "obstacle_one_side", 200.0, 0.0025, peak_az_g=0.075,
              peak_az_20ms_g=0.071, rms_az_g=0.008)
    write_run(tmp_path, "one-c", "obstacle_one_side", 200.0, 0.005, status="failed",
              complete=False)
    write_run(tmp_path, "up-c", "rough_upland", 100.0, 0.005, complete=False,
              peak_az_g=0.03, peak_az_20ms_g=0.03, rms_az_g=0.004)
    assert step_table.main([str(tmp_path)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("| surface | speed [m/h] | default step [s] | peak az [g], "
                               "step means, at 1.25 / 2.5 / 5 ms |")
    # the default step is 2.5 ms: halving it compares 1.25 with 2.5 ms
    assert lines[2] == ("| flat | 200 | 0.0025 | 0.3 / 0.25 / 0.2 | 0.2 / 0.21 / 0.2 | "
                        "0.01 / 0.0101 / 0.0102 | +20.0 % | -4.8 % | -1.0 % |")
    # rows in master.SURFACES order
    assert lines[3].startswith("| rough_upland (stalled) | 100 | 0.0025 | – / – / 0.03 |")
    # no run at half of its default: no halving figures
    assert lines[4] == ("| obstacle_one_side | 200 | 0.0025 | – / 0.075 / failed | "
                        "– / 0.071 / failed | – / 0.008 / failed | – | – | – |")


def test_a_folder_without_runs_is_an_error(tmp_path, capsys):
    assert step_table.main([str(tmp_path)]) == 2
    assert "no runs" in capsys.readouterr().err
