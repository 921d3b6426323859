"""Probe: maps/s of candidate student configs at 64x64, batch 64, torch fp32, 1 thread."""
import time, torch
from transpath.nn.model import ModelConfig, TransPathNet
torch.set_num_threads(1)
cands = {
    "compact (shipped)": dict(),
    "w8-16-32-128": dict(widths=(8, 16, 32, 128)),
    "w8-16-64-128": dict(widths=(8, 16, 64, 128)),
    "w8-16-32-64": dict(widths=(8, 16, 32, 64)),
    "w8-16-32-128 2blk": dict(widths=(8, 16, 32, 128), n_transformer_blocks=2),
    "w8-16-32-64 2blk": dict(widths=(8, 16, 32, 64), n_transformer_blocks=2),
    "w4-8-32-128": dict(widths=(4, 8, 32, 128)),
}
x = torch.randn(64, 2, 64, 64)
for name, ov in cands.items():
    cfg = ModelConfig.preset("compact", "ppm", **ov)
    m = TransPathNet(cfg).eval()
    n = sum(p.numel() for p in m.parameters())
    with torch.no_grad():
        m(x); m(x)
        ts = []
        for _ in range(3):
            t0 = time.perf_counter(); m(x); ts.append(time.perf_counter() - t0)
    print(f"{name:22s} params {n/1e3:7.1f}k  {64/min(ts):6.1f} maps/s", flush=True)
