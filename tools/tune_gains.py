"""Joint gain grid for both drives: the first reproduction's tuning, kept for comparison.

Superseded: its objective mixes both drives' errors, so DSDF numbers tuned with it are not
predictions. The preset's gains now come from tools/fit_controller.py, which fits on the
paper's single-source data only (docs/reproduction.md).

Usage: python3 tools/tune_gains.py ["--set k=v ..." physics overrides] [gains-json]
Needs `cargo build --release -p resodrive`. Grid axes come from KP, KD, KI, VR env vars.
Objective: sum over both drives and 0.001/0.025/0.1/1 mm/s of log10(1 + max error / nm).
"""
import itertools, json, subprocess, math, sys, os
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
from concurrent.futures import ThreadPoolExecutor
B=os.path.join(ROOT,"target/release/resodrive"); ST=os.path.join(ROOT,"stages/piline-single-axis.toml")
phys = sys.argv[1].split() if len(sys.argv)>1 else []
def run(drive, v, sets):
    dur = "1.0" if v==0.001 else "0.4"
    cmd=[B,"run",ST,"--drive",drive,"--velocity-mm-s",str(v),"--duration-s",dur,"--json"]+phys
    for s in sets: cmd += ["--set", s]
    out=subprocess.run(cmd,capture_output=True,text=True).stdout
    try: a=json.loads(out)["axes"]["x"]; return a["max_abs_error_nm"], a["noise_level_db"]
    except Exception: return 1e9, 0
import os
KP=eval(os.environ.get('KP','(3e5,1e6,3e6)'));KD=eval(os.environ.get('KD','(100,300,1000)'));KI=eval(os.environ.get('KI','(1e8,3e8,1e9)'));VR=eval(os.environ.get('VR','(1e-4,1e-3)'))
grid=[dict(kp=kp,kd=kd,ki=ki,vr=vr) for kp in KP for kd in KD for ki in KI for vr in VR]
if len(sys.argv)>2: grid=[json.loads(sys.argv[2])]
def evaluate(g):
    sets=[f"x.controller.kp_per_m={g['kp']}",f"x.controller.kd_s_per_m={g['kd']}",f"x.controller.ki_per_m_s={g['ki']}",f"x.controller.speed_ref_m_s={g['vr']}"]
    res={}
    for d in ("single_source","dsdf"):
        for v in (0.001,0.025,0.1,1.0):
            res[(d,v)]=run(d,v,sets)
    J=sum(math.log10(e+1) for e,_ in res.values())
    return J,g,res
with ThreadPoolExecutor(2) as ex:
    results=list(ex.map(evaluate,grid))
results.sort(key=lambda r:r[0])
for J,g,res in results[:8]:
    print("%.2f"%J, g, " ".join("%s@%g:%.0f"%(d[:2],v,e) for (d,v),(e,n) in res.items()))
import statistics
keys=list(results[0][2].keys())
print("median over grid:", " ".join("%s@%g:%.0f"%(d[:2],v,statistics.median(r[2][(d,v)][0] for r in results)) for (d,v) in keys))
print("median noise:", " ".join("%s@%g:%.0f"%(d[:2],v,statistics.median(r[2][(d,v)][1] for r in results)) for (d,v) in keys))
wins=sum(1 for r in results for v in (0.001,0.025,0.1,1.0) if r[2][('dsdf',v)][0] < r[2][('single_source',v)][0])
print("dsdf better in", wins, "of", 4*len(results))
