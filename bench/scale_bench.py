"""Scale-out benchmark on this machine: thumbnails per second through nginx with 1, 2 and 4 dot3d
replicas (and straight to one replica, for nginx's overhead), and the added latency of the Redis
job store against the in-process one.
   python3 bench/scale_bench.py build/bin/dot3d [REQUESTS]"""
import concurrent.futures
import json
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "scale"))
from cluster import Cluster, http  # noqa: E402

dot3d = sys.argv[1]
requests = int(sys.argv[2]) if len(sys.argv) > 2 else 48


def load(url, body, concurrency):
    def one(_):
        t = time.perf_counter()
        status, _, _ = http("POST", url + "/v1/render", body, "application/json")
        return status, time.perf_counter() - t
    # warm every replica's scene cache
    with concurrent.futures.ThreadPoolExecutor(concurrency) as pool:
        list(pool.map(one, range(8)))
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(concurrency) as pool:
        results = list(pool.map(one, range(requests)))
    wall = time.perf_counter() - t0
    ok = sum(1 for s, _ in results if s == 200)
    lat = sorted(l for _, l in results)
    return ok / wall, statistics.median(lat) * 1000, lat[int(len(lat) * 0.99) - 1] * 1000, ok


def job_latency(cluster, base_url, doc, n=20):
    totals, submits, polls = [], [], []
    for i in range(n):
        d = dict(doc)
        d["camera"] = {"yaw": i}
        t0 = time.perf_counter()
        job = cluster.submit(d, base_url)
        submits.append(time.perf_counter() - t0)
        while True:
            t = time.perf_counter()
            s = cluster.job(job, base_url)
            polls.append(time.perf_counter() - t)
            if s.get("status") == "done":
                break
            time.sleep(0.002)
        totals.append(time.perf_counter() - t0)
    ms = lambda v: statistics.median(v) * 1000  # noqa: E731
    return ms(totals), ms(submits), ms(polls)


print("machine: %d cores; %d requests a point" % (os.cpu_count(), requests))
probe = Cluster(dot3d, replicas=1, redis=False).start()
doc = json.loads(http("GET", probe.replica_url(0) + "/v1/samples/bumpy-sphere")[2])
doc["output"] = {"width": 256, "height": 256}
body = json.dumps(doc).encode()
print("asset: dot3d's bumpy-sphere sample (%d triangles, 256x256 normal map) at 256x256, %d kB body" %
      (len(doc["mesh"]["indices"]) // 3, len(body) // 1024))
for c in (1, 4):
    tps, p50, p99, ok = load(probe.replica_url(0), body, c)
    print("direct to one replica, concurrency %d: %.1f thumbnails/s, p50 %.1f ms, p99 %.1f ms (%d ok)" % (c, tps, p50, p99, ok))
inproc = job_latency(probe, probe.replica_url(0), doc)
probe.cleanup()

for n in (1, 2, 4):
    cluster = Cluster(dot3d, replicas=n).start()
    try:
        for c in (1, 4, 8):
            tps, p50, p99, ok = load(cluster.url, body, c)
            print("nginx + %d replica(s), concurrency %d: %.1f thumbnails/s, p50 %.1f ms, p99 %.1f ms (%d ok)" %
                  (n, c, tps, p50, p99, ok))
        if n == 1:
            redis = job_latency(cluster, cluster.replica_url(0), doc)
    finally:
        cluster.cleanup()
print("async job, submit to done (median of 20, polling every 2 ms): in-process %.1f ms, Redis %.1f ms" % (inproc[0], redis[0]))
print("  POST /v1/jobs: in-process %.2f ms, Redis %.2f ms; GET /v1/jobs/{id}: in-process %.2f ms, Redis %.2f ms" %
      (inproc[1], redis[1], inproc[2], redis[2]))
