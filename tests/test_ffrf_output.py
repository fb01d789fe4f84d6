"""cosim.ffrf_sole.output: the ParaView collection of the deformed soles."""


def test_pvd_collection_lists_the_files(tmp_path):
    import xml.etree.ElementTree as ET

    from cosim.ffrf_sole import write_pvd

    p = write_pvd(tmp_path / "s.pvd", [(0.0, "a_000000.vtu", 0), (0.005, "b & c.vtu", 1)])
    sets = ET.parse(p).getroot().find("Collection").findall("DataSet")
    assert [(float(d.get("timestep")), d.get("file"), d.get("part")) for d in sets] == [
        (0.0, "a_000000.vtu", "0"),
        (0.005, "b & c.vtu", "1"),
    ]
