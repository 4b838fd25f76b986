"""Dataset upload (CSV with explicit delimiter/decimal/unit row, MDF4), metadata, columns, delete,
and the row/column naming of malformed files."""

from __future__ import annotations



import numpy as np
import pytest

from .conftest import assert_problem

GERMAN = "Zeit;Verdrehwinkel;Moment\ns;°;N·m\n0,0;-1,5;-10,25\n0,1;0,0;0,5\n0,2;1,5;10,75\n".encode("cp1252", "replace")


def upload(client, content: bytes, filename="data.csv", **form):
    form = {k: ("true" if v is True else "false" if v is False else v) for k, v in form.items()}
    return client.post("/api/datasets", files={"file": (filename, content, "text/csv")}, data=form)


def test_csv_german_locale_with_unit_row(client):
    r = upload(client, "Zeit;Verdrehwinkel;Moment\ns;°;N·m\n0,0;-1,5;-10,25\n0,1;0,0;0,5\n0,2;1,5;10,75\n".encode(),
               kind="torsion_rig", delimiter=";", decimal=",", unit_row=True, name="rig run 1")
    assert r.status_code == 201, r.text
    meta = r.json()
    assert r.headers["location"] == f"/api/datasets/{meta['id']}"
    assert meta["name"] == "rig run 1" and meta["kind"] == "torsion_rig" and meta["format"] == "csv"
    assert meta["rows"] == 3 and meta["columns"] == ["Zeit", "Verdrehwinkel", "Moment"]
    assert meta["units"] == {"Zeit": "s", "Verdrehwinkel": "°", "Moment": "N·m"}
    assert meta["channels"] == {"time": "Zeit", "angle": "Verdrehwinkel", "torque": "Moment"}
    # kept for the analyses that re-read the original file (the diagnosis)
    assert (meta["delimiter"], meta["decimal"], meta["unit_row"]) == (";", ",", True)
    assert meta["summary"]["Moment"] == {"min": -10.25, "max": 10.75, "mean": pytest.approx(1.0 / 3)}
    data = client.get(f"/api/datasets/{meta['id']}/data", params={"columns": "Moment,Zeit"}).json()
    assert data == {"rows": 3, "total_rows": 3, "columns": {"Moment": [-10.25, 0.5, 10.75], "Zeit": [0.0, 0.1, 0.2]}}
    assert client.get(f"/api/datasets/{meta['id']}").json()["id"] == meta["id"]
    assert meta["id"] in [d["id"] for d in client.get("/api/datasets").json()["datasets"]]
    assert_problem(client.get(f"/api/datasets/{meta['id']}/data", params={"columns": "Drehzahl"}), 422, "query.columns")
    assert client.delete(f"/api/datasets/{meta['id']}").status_code == 204
    assert_problem(client.get(f"/api/datasets/{meta['id']}"), 404)


def test_cp1252_file_and_units_in_header(client):
    r = upload(client, "time [s],twist [deg],torque (Nm)\n0,1,2\n1,2,3\n".encode("cp1252"), kind="torsion_rig")
    assert r.status_code == 201, r.text
    assert r.json()["units"] == {"time": "s", "twist": "deg", "torque": "Nm"}
    assert upload(client, GERMAN, delimiter=";", decimal=",", unit_row=True).status_code == 201


def test_decimation(client):
    rows = "\n".join(f"{i},{i * i}" for i in range(1000))
    meta = upload(client, f"t,y\n{rows}\n".encode()).json()
    data = client.get(f"/api/datasets/{meta['id']}/data", params={"max_rows": 11}).json()
    assert data["rows"] == 11 and data["total_rows"] == 1000
    assert data["columns"]["t"][0] == 0 and data["columns"]["t"][-1] == 999


@pytest.mark.parametrize("content, form, row, column", [
    (b"time,angle,torque\n0,1,2\n0.1,1,x\n", {}, 3, "torque"),
    (b"time,angle,torque\n0,1,2\n0.1,1\n", {}, 3, "angle"),
    (b"time,angle,torque\n0,1,2\n0.1,1,2,3\n", {}, 3, None),
    (b"time,angle,torque\n0,1,2\n0.1,1,nan\n", {}, 3, "torque"),
    (b"time;angle;torque\n0;1,5;2\n", {"delimiter": ";"}, 2, "angle"),
    (b"time;angle;torque\n0;1;2\n", {}, 1, "time;angle;torque"),
    (b"time,time\n0,1\n", {}, 1, "time"),
    (b"time,angle\n", {}, 2, None),
    (b"", {}, 1, None),
    (b"time,angle,torque\ns,deg\n0,1,2\n", {"unit_row": True}, 2, None),
])
def test_malformed_csv_names_row_and_column(client, content, form, row, column):
    body = assert_problem(upload(client, content, **form), 422)
    err = body["errors"][0]
    assert err["field"] == "body.file" and err.get("row") == row and err.get("column") == column, err


def test_upload_option_errors(client):
    assert_problem(upload(client, b"t,a\n0,1\n", delimiter="|"), 422, "body.delimiter")
    assert_problem(upload(client, b"t,a\n0,1\n", delimiter=",", decimal=","), 422, "body.decimal")
    assert_problem(upload(client, b"t,a\n0,1\n", channels="{not json"), 422, "body.channels")
    body = assert_problem(upload(client, b"t,a\n0,1\n", kind="torsion_rig"), 422, "body.file")
    assert "angle" in body["detail"]
    ok = upload(client, b"t,a,b\n0,1,2\n", kind="torsion_rig", channels='{"angle": "a", "torque": "b"}')
    assert ok.status_code == 201 and ok.json()["channels"]["angle"] == "a"
    assert_problem(upload(client, b"t,a\n0,1\n", channels='{"angle": "zz"}'), 422)
    assert_problem(client.post("/api/datasets", json={"file": "x"}), 415)


def test_upload_size_limit(client):
    big = b"t,a\n" + b"0,1\n" * 300_000  # 1.2 MB > the 1 MB test limit
    assert_problem(upload(client, big), 413)


def test_mdf4_upload(client, tmp_path):
    asammdf = pytest.importorskip("asammdf")
    t = np.linspace(0, 1, 101)
    mdf = asammdf.MDF(version="4.10")
    mdf.append([asammdf.Signal(np.sin(t), t, name="twist", unit="deg"),
                asammdf.Signal(10 * np.sin(t), t, name="torque_meas", unit="Nm")])
    path = tmp_path / "rig.mf4"
    mdf.save(path, overwrite=True)
    content = path.read_bytes()
    r = upload(client, content, filename="rig.mf4", kind="torsion_rig",
               channels='{"angle": "twist", "torque": "torque_meas"}')
    assert r.status_code == 201, r.text
    meta = r.json()
    assert meta["format"] == "mdf4" and meta["rows"] == 101
    assert meta["units"] == {"time": "s", "twist": "deg", "torque_meas": "Nm"}
    body = assert_problem(upload(client, content, filename="rig.mf4", channels='{"angle": "nope"}'), 422)
    assert body["errors"][0]["column"] == "nope"
    assert_problem(upload(client, content, filename="rig.mf4"), 422)


def test_mdf4_without_asammdf_is_415(monkeypatch):
    import builtins

    from dmflab_api.datasets import readers

    real_import = builtins.__import__

    def no_asammdf(name, *a, **kw):
        if name.startswith("asammdf"):
            raise ModuleNotFoundError("No module named 'asammdf'", name="asammdf")
        return real_import(name, *a, **kw)

    monkeypatch.setattr(builtins, "__import__", no_asammdf)
    out = readers.import_dataset(b"MDF     4.10", "x.mf4", kind="time_series", delimiter=",", decimal=".",
                                 unit_row=False, channels={"speed": "n"}, out_path="/nonexistent/x.npz")
    assert out[0] == "unsupported" and "mdf" in out[1]


def test_arrays_written_atomically(tmp_path):
    from dmflab_api.storage.files import read_arrays, write_arrays_atomic

    p = tmp_path / "d.npz"
    write_arrays_atomic(p, {"a b": np.arange(3.0), "c": np.ones(3)})
    assert [x.name for x in tmp_path.iterdir()] == ["d.npz"]  # no temporary file left
    back = read_arrays(p)
    assert list(back) == ["a b", "c"] and back["a b"].tolist() == [0, 1, 2]



def test_dataset_kinds_are_the_cores_and_old_names_are_refused(client):
    """One kind vocabulary: the diagnosis's torsion_rig, dynamic_stiffness, order_tracks, plus time_series.
    The hyphenated names of earlier servers are a 422 that lists the allowed values."""
    ok = upload(client, b"t,twist_deg,torque_Nm\n0,1,2\n1,2,3\n", kind="torsion_rig")
    assert ok.status_code == 201 and ok.json()["kind"] == "torsion_rig"
    assert (ok.json()["delimiter"], ok.json()["decimal"], ok.json()["unit_row"]) == (",", ".", False)
    assert upload(client, b"t,x\n0,1\n").json()["kind"] == "time_series"  # the default
    for old in ("torsion-rig", "dynamic-stiffness", "order-track", "time-series"):
        body = assert_problem(upload(client, b"t,twist_deg,torque_Nm\n0,1,2\n", kind=old), 422, "body.kind")
        rule = next(e["rule"] for e in body["errors"] if e["field"] == "body.kind")
        for k in ("torsion_rig", "dynamic_stiffness", "order_tracks", "time_series"):
            assert k in rule, rule


def test_datasets_stored_by_an_earlier_server_read_in_todays_vocabulary(tmp_path):
    """A database of an earlier server (hyphenated kind, no CSV option columns) opens: the columns are
    added, the kind is mapped, the CSV options default to ',' and '.'."""
    import sqlite3

    from dmflab_api import mappers
    from dmflab_api.storage.db import Store

    db = tmp_path / "old.db"
    con = sqlite3.connect(db)
    con.execute("create table datasets (id varchar(32) primary key, name varchar(256), kind varchar(32), "
                "format varchar(16), rows integer, columns json, units json, channels json, summary json, path text, "
                "bytes integer, created datetime)")
    con.execute("insert into datasets values ('a', 'old', 'torsion-rig', 'csv', 1, '[]', '{}', '{}', '{}', 'p', 1, "
                "'2026-01-01 00:00:00')")
    con.commit()
    con.close()
    store = Store(f"sqlite:///{db}")
    store.create_all()
    store.create_all()  # idempotent
    out = mappers.dataset_response(store.get_dataset("a"))
    assert out["kind"] == "torsion_rig" and (out["delimiter"], out["decimal"], out["unit_row"]) == (",", ".", False)
    store.dispose()
