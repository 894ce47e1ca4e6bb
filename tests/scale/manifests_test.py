"""The deployment files say what the README says: they parse, probes hit /readyz and /healthz,
graceful termination outlasts dot3d's drain deadline, the HPA scales on CPU, nginx's body limit
matches dot3d's, and the compose file puts nginx in front of dot3d and Redis.
   python3 manifests_test.py SOURCE_DIR"""
import glob
import os
import re
import sys

import yaml

src = sys.argv[1]
failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


docs = {}
for f in sorted(glob.glob(os.path.join(src, "docker", "k8s", "*.yaml"))):
    for d in yaml.safe_load_all(open(f)):
        if d and "kind" in d:
            docs[(d["kind"], d["metadata"]["name"])] = d
check(("Deployment", "dot3d") in docs and ("Service", "dot3d") in docs and ("HorizontalPodAutoscaler", "dot3d") in docs,
      "k8s: Deployment, Service and HPA for dot3d")
check(("StatefulSet", "dot3-redis") in docs and ("Service", "dot3-redis") in docs, "k8s: the Redis dependency")
for name in ("dot3d", "dot3d-gpu"):
    dep = docs[("Deployment", name)]
    pod = dep["spec"]["template"]["spec"]
    c = pod["containers"][0]
    env = {e["name"]: e.get("value") for e in c["env"]}
    drain_s = int(env.get("DOT3_DRAIN_TIMEOUT_MS", "20000")) / 1000
    check(pod["terminationGracePeriodSeconds"] > drain_s + 10, name + ": terminationGracePeriodSeconds outlasts the drain")
    check(c["readinessProbe"]["httpGet"]["path"] == "/readyz" and c["livenessProbe"]["httpGet"]["path"] == "/healthz",
          name + ": readiness on /readyz, liveness on /healthz")
    check("requests" in c["resources"] and "limits" in c["resources"], name + ": resource requests and limits")
    check(env.get("DOT3_JOBS_REDIS", "").startswith("redis://"), name + ": jobs in Redis")
gpu = docs[("Deployment", "dot3d-gpu")]["spec"]["template"]["spec"]["containers"][0]
check(gpu["resources"]["limits"].get("nvidia.com/gpu") == 1, "gpu: asks for nvidia.com/gpu")
check({"name": "DOT3_EGL_PLATFORM", "value": "device"} in gpu["env"], "gpu: selects the EGL device platform")
hpa = docs[("HorizontalPodAutoscaler", "dot3d")]
check(hpa["spec"]["metrics"][0]["resource"]["name"] == "cpu", "hpa: scales on CPU")

compose = yaml.safe_load(open(os.path.join(src, "docker", "compose.yaml")))
services = compose["services"]
check(set(services) >= {"nginx", "dot3d", "redis"}, "compose: nginx, dot3d and redis")
check("ports" not in services["dot3d"] and "ports" in services["nginx"], "compose: only nginx publishes a port (dot3d scales)")
check(services["dot3d"]["environment"]["DOT3_JOBS_REDIS"].startswith("redis://redis"), "compose: dot3d uses the redis service")
grace = int(services["dot3d"]["stop_grace_period"].rstrip("s"))
check(grace > int(services["dot3d"]["environment"]["DOT3_DRAIN_TIMEOUT_MS"]) / 1000, "compose: stop_grace_period outlasts the drain")

conf = open(os.path.join(src, "docker", "nginx", "dot3d.conf")).read()
body = re.search(r"client_max_body_size (\d+)m;", conf)
config_cpp = open(os.path.join(src, "server", "config.hpp")).read()
limit = re.search(r"body_limit = (\d+)u << 20", config_cpp)
check(body and limit and body.group(1) == limit.group(1), "nginx: client_max_body_size matches dot3d's body limit")
check("non_idempotent" in conf.split("location /")[0] + conf.split("location ~")[1].split("}")[0],
      "nginx: renders are retried on another replica")
check("hash $asset consistent;" in conf and "$arg_asset" in conf and "/v1/assets/" in conf,
      "nginx: stored assets route by id (hash $asset consistent, from asset= or the path)")
print("%d failures" % len(failures))
sys.exit(1 if failures else 0)
