#!/usr/bin/env python3
"""Writes the seed corpus of fuzz_config (tests/fuzz/corpus/): the example
configs as they are, and broken variants of them. Input layout (see
config_path.hpp): TOML text, then NUL-separated --set strings.

Run from anywhere: python3 tests/fuzz/make_corpus.py
"""
import pathlib
import shutil

here = pathlib.Path(__file__).resolve().parent
root = here.parent.parent
out = here / "corpus"
if out.exists():
    shutil.rmtree(out)
out.mkdir()


def put(name, data):
    if isinstance(data, str):
        data = data.encode("utf-8")
    (out / name).write_bytes(data)


examples = sorted((root / "examples").rglob("*.toml"))
for p in examples:  # named by folder too: examples/avalanches/study-quick.toml is not examples/paper/study-quick.toml
    put(f"example-{p.parent.name}-{p.stem}.toml", p.read_bytes())
dry = (root / "examples/paper/dry.toml").read_text()
wet = (root / "examples/paper/wet-1N.toml").read_text()

small = ("seed = 3\n[silo]\nheight = 0.15\nwidth = 0.05\nhopper_angle_deg = 60.0\noutlet_width = 0.008\n"
         "[sample]\ncount = 150\nradius_min = 0.001\nradius_max = 0.0012\n")
put("small.toml", small)
put("empty.toml", "")
put("models-willett.toml", small + "[contact]\nmodel = \"willett\"\nbridge_volume = 1e-12\nviscosity = 1e-3\n")
put("models-rabinovich.toml", small + "[contact]\nmodel = \"rabinovich\"\nrupture_distance = 2e-5\ncontact_angle_deg = 20\n")
put("models-soulie.toml", small + "[contact]\nmodel = \"soulie\"\nbridge_volume = 1e-12\nsurface_tension = 0.07\n"
    "viscous_cutoff = 1e-7\nwet_walls = true\nwetting_start = \"generation\"\n")
put("models-bond-toroidal.toml", small + "[contact]\nmodel = \"bond\"\nmax_bridge_force = \"toroidal\"\n"
    "rupture_distance = 2e-5\nbond_new_contacts = true\n")
put("probes-custom.toml", small + "[probes]\nrange = \"custom\"\nstart = 0.01\nend = 0.05\ncount = 5\nbin_width = 1e-3\n")
put("time-dt.toml", small + "[time]\ndt = 1e-6\n[output]\ninterval = 1e-3\n")
put("time-fraction.toml", small + "[time]\ndt_fraction = 0.05\n[neighbor]\nskin = 2e-4\nsort_every = 0\n")
put("all-sections.toml", small + "[physics]\ngravity = 0\n[settle]\nmin_time = 0\nmax_time = 1\nke_per_particle = 1e-9\n"
    "fill_end_ke_ratio = 0.5\n[discharge]\nmax_time = 1\nremoval_depth = 0.01\n[jam]\nquiet_time = 0.1\n"
    "ke_per_particle = 1e-7\n[safety]\nmax_overlap_fraction = 1.0\n[sample.x]\n")

# Avalanche runs (docs/avalanches.md): valid tables, then the refusals.
aval = small + "[jam]\nquiet_time = 0.15\n"
put("avalanche-kick.toml", aval + "[avalanche]\ncount = 4\nmax_time = 3.0\nkick_speed = 0.5\nkick_radius = 0.004\n"
    "fit_min_size = 2\n")
put("avalanche-remove-lowest.toml", aval + "[avalanche]\ncount = 4\nmax_time = 3.0\nunclog = \"remove_lowest\"\n")
put("avalanche-kick-key-with-remove.toml", aval + "[avalanche]\nunclog = \"remove_lowest\"\nkick_speed = 0.5\n")
put("avalanche-max-time-below-quiet.toml", aval + "[avalanche]\nmax_time = 0.1\n")
put("avalanche-with-discharge-max-time.toml", aval + "[discharge]\nmax_time = 5\n[avalanche]\ncount = 3\n")
put("avalanche-bad-unclog.toml", aval + "[avalanche]\nunclog = \"blow\"\n")
for i, (k, v) in enumerate([("avalanche.count", "0"), ("avalanche.count", "1e7"), ("avalanche.kick_speed", "0"),
                            ("avalanche.kick_speed", "11"), ("avalanche.kick_radius", "-1"),
                            ("avalanche.kick_radius", "1"), ("avalanche.max_time", "nan"),
                            ("avalanche.fit_min_size", "-3"), ("avalanche.count", '"many"')]):
    put(f"avalanche-set-{i}.toml", aval + "[avalanche]\ncount = 2\n" + "\0" + f"{k}={v}")

# Wrong types.
for i, (k, v) in enumerate([("silo.outlet_width", '"wide"'), ("sample.count", "10.5"), ("contact.model", "3"),
                            ("contact.friction", "true"), ("seed", "1979-05-27T07:32:00Z"), ("silo.height", "[1, 2]"),
                            ("sample.mass_model", "{ a = 1 }"), ("contact.wet_walls", '"yes"'),
                            ("probes.count", "1e3"), ("silo.width", "0x10"), ("time.dt", "07:32:00")]):
    sec, _, key = k.rpartition(".")
    put(f"type-{i}.toml", (f"[{sec}]\n" if sec else "") + f"{key} = {v}\n")
    put(f"type-{i}-set.toml", small + "\0" + f"{k}={v}")
put("type-table-as-value.toml", "silo = 1\n" + small.split("[silo]")[0])
put("type-array-of-tables.toml", "[[silo]]\nheight = 1\n[[silo]]\nwidth = 2\n")
put("type-value-as-table.toml", small + "[silo.height]\nx = 1\n")

# Unknown keys.
put("unknown-typo.toml", small.replace("outlet_width", "outlet_widht"))
put("unknown-section.toml", small + "[nonsense]\nfoo = 1\n[contact.wall.deep]\nbar = 2\n")
put("unknown-model-key.toml", small + "[contact]\nmodel = \"dry\"\nmax_bridge_force = 1.0\n")

# Numbers at the edges.
edges = ["1e308", "-1e308", "1.7976931348623157e308", "nan", "+nan", "-nan", "inf", "-inf", "0", "-0.0", "1e-320",
         "5e-324", "9223372036854775807", "-9223372036854775808", "0o777", "0b1011", "1_000_000", "-1"]
keys = ["silo.height", "silo.width", "silo.outlet_width", "silo.hopper_angle_deg", "silo.thickness", "sample.count",
        "sample.radius_min", "sample.radius_max", "sample.density", "contact.normal_stiffness",
        "contact.tangential_stiffness", "contact.friction", "contact.normal_damping", "time.dt", "time.dt_fraction",
        "output.interval", "neighbor.skin", "neighbor.sort_every", "seed", "settle.max_time", "probes.count",
        "physics.gravity", "contact.wall.normal_stiffness"]
n = 0
for k in keys:
    for e in edges:
        n += 1
        if n % 3:  # a third of the pairs is plenty: the fuzzer mutates the rest
            continue
        put(f"num-{k}-{e}.toml".replace("+", "p"), small + "\0" + f"{k}={e}")
put("num-tiny-radius.toml", small.replace("0.001\n", "1e-200\n").replace("0.0012", "1e-200"))
put("num-huge-density.toml", small + "\0sample.density=1e300\0silo.thickness=1e10\0time.dt=1e-6")
put("num-tiny-density.toml", small + "\0sample.density=1e-300\0contact.normal_stiffness=1e300")
put("num-angle-89.toml", small + "\0silo.hopper_angle_deg=89.9999999\0silo.height=1e300")

# Deep and odd tables.
put("deep-headers.toml", "[" + ".".join(["a"] * 200) + "]\nx = 1\n")
put("deep-dotted.toml", ".".join(["b"] * 500) + " = 1\n")
put("deep-inline.toml", "x = " + "{ a = " * 100 + "1" + " }" * 100 + "\n")
put("deep-array.toml", "silo.height = " + "[" * 100 + "1" + "]" * 100 + "\n")
put("many-keys.toml", small + "[z]\n" + "".join(f"k{i} = {i}\n" for i in range(300)))
put("long-key.toml", small + "[silo]\n" + "outlet_width" * 200 + " = 1\n")

# Unicode.
put("unicode-key.toml", small + '[silo]\n"höhe" = 1\n"😀" = 2\n"\u202eoutlet" = 3\n')
put("unicode-section.toml", '["sïlo"]\nheight = 1\n')
put("unicode-value.toml", small + '[contact]\nmodel = "drÿ"\n')
put("unicode-escapes.toml", small + '[contact]\nmodel = "\\u0064ry\\U0001F600"\n')
put("bad-utf8.toml", small.encode() + b"[silo]\n\"\xff\xfe\" = 1\n")
put("bom.toml", b"\xef\xbb\xbf" + small.encode())

# Truncated files.
for name, text in (("dry", dry), ("wet", wet)):
    for frac in (0.1, 0.33, 0.5, 0.77, 0.95):
        put(f"truncated-{name}-{int(frac * 100)}.toml", text[: int(len(text) * frac)])
put("truncated-string.toml", small + '[contact]\nmodel = "dr')
put("truncated-table.toml", small + "[contac")
put("truncated-inline.toml", "x = { a = 1, b = ")

# Overrides (--set): after a NUL.
put("set-paper.toml", dry + "\0silo.outlet_width=0.008\0contact.model=bond\0contact.max_bridge_force=1")
put("set-bare-word.toml", small + "\0contact.model=bridge_linear\0contact.max_bridge_force=2\0contact.rupture_distance=1e-5")
put("set-bad.toml", small + "\0=1\0novalue\0silo.height.x=1\0silo..height=1")
put("set-spaces.toml", small + "\0 silo . width = 0.06 \0 = \0.=.\0seed=[1,{a=1}]")
put("set-multiline.toml", small + "\0silo.height=1\n[x]\ny=2\0contact.model=\"\"\"dry\"\"\"")
put("set-table.toml", small + "\0silo={height=0.2}\0contact.wall=1")
print(f"wrote {len(list(out.iterdir()))} files to {out}")
