# SPDX-License-Identifier: GPL-3.0-or-later
"""The manifest validates and Blender's own tool builds a zip with the add-on and nothing else."""

from __future__ import annotations

import subprocess
import sys
import tomllib
import zipfile

import dev_extension
import pytest


def _ext_tool(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, dev_extension.blender_ext_tool(), *args],
                          capture_output=True, text=True, check=False)


@pytest.fixture(scope="module")
def manifest(repo_root) -> dict:
    with open(repo_root / "blender_manifest.toml", "rb") as f:
        return tomllib.load(f)


@pytest.fixture(scope="module")
def built_zip(repo_root, tmp_path_factory):
    out = tmp_path_factory.mktemp("package")
    proc = _ext_tool("build", "--source-dir", str(repo_root), "--output-dir", str(out))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    zips = list(out.glob("*.zip"))
    assert len(zips) == 1, proc.stdout
    return zips[0]


def test_manifest_validates(repo_root):
    proc = _ext_tool("validate", str(repo_root))
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_manifest_fields(manifest):
    assert manifest["id"] == "io_scene_x"
    assert manifest["type"] == "add-on"
    assert manifest["blender_version_min"] == "4.2.0"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert manifest["tags"] == ["Import-Export"]
    assert not manifest["tagline"].endswith((".", "!", "?", ","))
    assert not manifest["permissions"]["files"].endswith(".")


def test_a_broken_manifest_is_rejected(tmp_path, repo_root):
    """The validate step can fail: a two-part version is refused."""
    text = (repo_root / "blender_manifest.toml").read_text().replace('version = "0.1.0"', 'version = "0.1"')
    (tmp_path / "blender_manifest.toml").write_text(text)
    (tmp_path / "__init__.py").write_text("")
    proc = _ext_tool("validate", str(tmp_path))
    assert proc.returncode != 0
    assert "version" in proc.stdout + proc.stderr


def test_zip_name_follows_id_and_version(built_zip, manifest):
    assert built_zip.name == f"{manifest['id']}-{manifest['version']}.zip"


def test_zip_holds_the_add_on(built_zip, repo_root):
    names = set(zipfile.ZipFile(built_zip).namelist())
    dev = ("tests", "bench", "samples", "scripts", "build", "docs")
    modules = {p.relative_to(repo_root).as_posix() for p in repo_root.rglob("*.py")
               if p.relative_to(repo_root).parts[0] not in dev and "__pycache__" not in p.parts}
    assert {"__init__.py", "xfile_core/model.py", "ui/operators.py", "cli/batch.py"} <= modules
    missing = sorted(modules - names)
    assert not missing, f"{missing} missing from {built_zip.name}"
    assert "blender_manifest.toml" in names


def test_zip_leaves_out_dev_files(built_zip):
    names = zipfile.ZipFile(built_zip).namelist()
    dev_prefixes = ("tests/", "bench/", ".ci/", ".git", "samples/", "scripts/", "build/", "docs/")
    assert not [n for n in names if n.startswith(dev_prefixes)]
    assert not [n for n in names if "__pycache__" in n or n.endswith(".pyc")]
    assert not {"Makefile", "pyproject.toml", ".gitignore"} & set(names)
