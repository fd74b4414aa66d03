"""ocplab.QP: QPs dumped by a run, solved with both solvers, dumped and read back."""
import pytest

import ocplab


def test_dumped_qps_solve_with_both_solvers_and_round_trip(small_step, tmp_path, cache):
    out = tmp_path / "run"
    r = ocplab.run(small_step, out=str(out), plan_cache=cache, dump_qp="0,5")
    assert r.ok
    for row in (0, 5):
        q = ocplab.QP.load(str(out / f"qp_{row}.json"))
        assert q.horizon == small_step["controller.N"]
        assert q.nx[0] == 12 and q.nu[0] == 6
        structured = q.solve("structured")
        condensed = q.solve("condensed")
        assert structured["status"] in ("success", "acceptable")
        assert condensed["status"] in ("success", "acceptable")
        assert structured["objective"] == pytest.approx(condensed["objective"], rel=1e-6, abs=1e-8)
        assert len(structured["x"]) == q.horizon + 1
        # dump -> load and dict -> QP give the same problem.
        path = tmp_path / f"again_{row}.json"
        q.dump(str(path))
        again = ocplab.QP.load(str(path))
        assert again.to_dict() == q.to_dict()
        assert ocplab.QP.from_dict(q.to_dict()).solve()["objective"] == pytest.approx(structured["objective"],
                                                                                      rel=1e-12, abs=1e-12)
    with pytest.raises(ocplab.ValidationError) as e:
        q.solve("no-such-solver")
    assert e.value.field == "solver"


def test_bad_files_and_dump_requests_name_the_field(small_step, tmp_path, cache):
    bad = tmp_path / "bad.json"
    bad.write_text('{"format": "ocplab-ocp-qp", "stages": 3}')
    with pytest.raises(ocplab.ValidationError):
        ocplab.QP.load(str(bad))
    with pytest.raises(ocplab.ValidationError) as e:
        ocplab.run(small_step, out=str(tmp_path / "r"), plan_cache=cache, dump_qp="x")
    assert e.value.field == "--dump-qp"
    with pytest.raises(ocplab.ValidationError):
        ocplab.run(small_step, plan_cache=cache, dump_qp="0")  # no out
