"""vdvp.__version__ and version_info equal `vdvp --version --json`."""

import json

import vdvp
from conftest import run_cli


def test_version_matches_cli():
    cli = json.loads(run_cli("--version", "--json").stdout)
    assert vdvp.__version__ == cli["version"]
    assert vdvp.version_info == {"version": cli["version"], "git_sha": cli["git_sha"],
                                 "git_dirty": cli["git_dirty"],
                                 "model_version": cli["model_version"]}
