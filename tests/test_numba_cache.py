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
