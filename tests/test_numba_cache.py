"""Cold start: where numba's compile cache goes, and the one line a compile prints."""

import types

from numba.core import event

from cpg_mujoco import _numba_cache as nc


def test_a_read_only_install_caches_in_the_user_folder(monkeypatch, tmp_path):
    monkeypatch.delenv(nc.ENV, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setattr(nc, "package_writable", lambda: False)
    import numba.core.config as config

    monkeypatch.setattr(config, "CACHE_DIR", config.CACHE_DIR)  # restored after the test
    want = tmp_path / "cpg-mujoco" / "numba"
    assert nc.setup() == str(want) and want.is_dir()
    assert nc.where() == str(want) and config.CACHE_DIR == str(want)  # numba imported first


def test_a_writable_install_or_the_users_setting_is_left_alone(monkeypatch, tmp_path):
    monkeypatch.delenv(nc.ENV, raising=False)
    monkeypatch.setattr(nc, "package_writable", lambda: True)
    assert nc.setup() is None and nc.ENV not in __import__("os").environ
    monkeypatch.setenv(nc.ENV, str(tmp_path))
    monkeypatch.setattr(nc, "package_writable", lambda: False)
    assert nc.setup() is None and nc.where() == str(tmp_path)


def test_the_package_is_writable_in_a_checkout():
    assert nc.package_writable()


def _compile_event(module):
    fn = types.SimpleNamespace(py_func=types.SimpleNamespace(__module__=module))
    event.broadcast(event.Event("numba:compile", event.EventStatus.START, data={"dispatcher": fn}))


def test_a_compile_of_the_package_prints_one_line(monkeypatch, capsys):
    nc.announce()
    monkeypatch.setattr(nc, "_announced", False)
    _compile_event("some_other_package")
    assert capsys.readouterr().err == ""
    _compile_event("cpg_mujoco.loop.step")
    _compile_event("cpg_mujoco.rhythm")
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "compiling the step loop" in err


def _package(tmp_path):
    src = tmp_path / "pkg"
    (src / "loop").mkdir(parents=True)
    (src / "loop" / "__init__.py").write_text("")
    (src / "block.py").write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return x\n")
    (src / "figures.py").write_text("import matplotlib\n")
    (src / "loop" / "step.py").write_text("from ..block import f\n@kernel\ndef g(x):\n    return f(x)\n")
    for d in (src, src / "loop"):
        (d / "__pycache__").mkdir()
        (d / "__pycache__" / "m.f-3.py311.nbi").write_text("index")
        (d / "__pycache__" / "m.f-3.py311.1.nbc").write_text("code")
        (d / "__pycache__" / "m.cpython-311.pyc").write_text("bytecode")
    return src, [src, src / "loop"], [src / "__pycache__", src / "loop" / "__pycache__"]


def test_an_edit_of_any_compiled_file_drops_the_whole_cache(tmp_path, monkeypatch):
    src, folders, caches = _package(tmp_path)
    monkeypatch.setattr(nc, "PACKAGE", src)

    def cached():
        return sorted(p.name for c in caches for p in c.glob("*.nb*"))

    assert nc.refresh(folders, caches) and cached() == []  # no stamp yet: made from unknown sources
    assert (src / "__pycache__" / "m.cpython-311.pyc").is_file()  # Python's own bytecode stays
    (src / "__pycache__" / "m.f-3.py311.nbi").write_text("index")  # compiled again
    assert not nc.refresh(folders, caches) and cached() == ["m.f-3.py311.nbi"]
    (src / "figures.py").write_text("import matplotlib.pyplot\n")  # no compiled code: kept
    assert not nc.refresh(folders, caches) and cached() == ["m.f-3.py311.nbi"]
    # the loop inlines block.py's kernel: numba itself sees only step.py's stamp
    (src / "block.py").write_text("from numba import njit\n@njit(cache=True)\ndef f(x):\n    return -x\n")
    assert nc.refresh(folders, caches) and cached() == []


def test_the_cache_folders_follow_numbas_locator(monkeypatch, tmp_path):
    from numba.core.caching import UserProvidedCacheLocator

    monkeypatch.setenv(nc.ENV, str(tmp_path))
    import numba.core.config as config

    monkeypatch.setattr(config, "CACHE_DIR", str(tmp_path))
    step = nc.PACKAGE / "loop" / "step.py"
    import cpg_mujoco.loop.step as mod

    want = UserProvidedCacheLocator(mod._steps.py_func, str(step))._cache_path
    assert str(nc.cache_folders([nc.PACKAGE / "loop"])[0]) == want
