"""A script that starts a campaign at its top level (no main guard) is told what to add."""

import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("distributed")

SPEC = 'scenario = 1\ncontrollers = ["PD"]\nsamples = 1\nseed = 0\n[fixed]\nduration = 0.05\n'


def _script(call: str) -> str:
    return (
        textwrap.dedent(
            """
        from pathlib import Path
        from t3kr.experiments.campaign.runner import run_campaign
        from t3kr.experiments.campaign.spec import load_spec
        """
        )
        + call
    )


@pytest.mark.slow
@pytest.mark.parametrize("guarded", [False, True])
def test_a_campaign_script_without_a_main_guard_is_told_what_to_add(tmp_path, guarded):
    (tmp_path / "spec.toml").write_text(SPEC)
    call = 'run_campaign(load_spec(Path("spec.toml")), Path("out"), workers=1)\nprint("finished")\n'
    if guarded:
        call = 'if __name__ == "__main__":\n' + textwrap.indent(call, "    ")
    (tmp_path / "script.py").write_text(_script(call))
    done = subprocess.run([sys.executable, "script.py"], cwd=tmp_path, capture_output=True, text=True, timeout=180)
    if guarded:
        assert done.returncode == 0 and "finished" in done.stdout, done.stderr
    else:
        assert done.returncode != 0
        last = done.stderr.strip().splitlines()[-1]
        assert 'if __name__ == "__main__":' in last and "Nanny" not in last


def test_a_task_in_a_spawned_process_of_a_guarded_script_is_not_refused(tmp_path):
    (tmp_path / "pool.py").write_text(
        textwrap.dedent(
            """
            import multiprocessing

            from t3kr.experiments.campaign.runner import refuse_inside_a_worker_import


            def task(_):
                refuse_inside_a_worker_import()  # after the import of this script: a task may start a campaign
                return "ok"


            if __name__ == "__main__":
                with multiprocessing.get_context("spawn").Pool(1) as pool:
                    print(pool.map(task, [0]))
            """
        )
    )
    done = subprocess.run([sys.executable, "pool.py"], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "['ok']" in done.stdout, done.stderr
