# Prints "sim_time_ns colour colour ..." (colours as packed RGBA u32) for every row of an entity of an .rrd
# that carries Points3D colours: rerun_sdk's own reader, used by tests/presenter_viewer.rs.
# Usage: python rrd_colours.py FILE.rrd /entity/path
import sys
import pyarrow as pa
from rerun.experimental import RrdReader
for c in RrdReader(sys.argv[1]).stream().to_chunks():
    if c.entity_path != sys.argv[2] or c.is_static:
        continue
    b = c.to_record_batch()
    if "Points3D:colors" not in b.schema.names:
        continue
    times = b.column("sim_time").cast(pa.int64()).to_pylist()
    for t, colours in zip(times, b.column("Points3D:colors").to_pylist()):
        if colours:
            print(t, " ".join(str(x) for x in colours))
