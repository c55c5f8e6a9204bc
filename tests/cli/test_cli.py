"""The command line: help, argument errors and exit codes."""

from __future__ import annotations

import subprocess
import sys

from affine_bake import cli


def test_module_help_lists_subcommands(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "affine_bake", "--help"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    for verb in ("bake", "demo", "build-extension", "validate-extension"):
        assert verb in proc.stdout


def test_unknown_subcommand_is_bad_input(capsys):
    assert cli.main(["frobnicate"]) == cli.EXIT_BAD_INPUT
    assert "invalid choice" in capsys.readouterr().err


def test_bake_without_required_flags_is_bad_input(capsys):
    assert cli.main(["bake", "x.blend"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err
    assert cli.main(["bake", "x.blend", "--out", "o"]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert "--object" in err and "--all" in err and "Traceback" not in err
