"""Which commit made a run: a changed result file leaves a checkout clean, a changed code file makes it dirty."""

import shutil
import subprocess

import pytest

from slamlens.version import describe_checkout

pytestmark = pytest.mark.skipif(shutil.which("git") is None, reason="git not installed")


def git(repo, *args):
    subprocess.run(["git", "-c", "user.name=t", "-c", "user.email=t@t", *args], cwd=repo, check=True,
                   capture_output=True)  # fmt: skip


def test_only_code_changes_make_a_checkout_dirty(tmp_path, monkeypatch):
    monkeypatch.setenv("GIT_CEILING_DIRECTORIES", str(tmp_path))  # "outside" stays outside any checkout
    repo = tmp_path / "repo"
    (repo / "src" / "pkg").mkdir(parents=True)
    (repo / "results").mkdir()
    (repo / "src" / "pkg" / "engine.py").write_text("x = 1\n")
    (repo / "results" / "table.md").write_text("| a |\n")
    git(repo, "init", "-q")
    git(repo, "add", "-A")
    git(repo, "commit", "-q", "-m", "first")
    head = subprocess.run(["git", "rev-parse", "--short=7", "HEAD"], cwd=repo, capture_output=True, text=True)
    commit = head.stdout.strip()
    assert describe_checkout(repo / "src" / "pkg") == commit  # asked from a sub-folder, as the package does
    (repo / "results" / "table.md").write_text("| b |\n")  # a reproduction rewriting its table
    (repo / "untracked.txt").write_text("new\n")
    assert describe_checkout(repo) == commit
    (repo / "src" / "pkg" / "engine.py").write_text("x = 2\n")
    assert describe_checkout(repo) == commit + "-dirty"
    outside = tmp_path / "outside"
    outside.mkdir()
    assert describe_checkout(outside) is None
