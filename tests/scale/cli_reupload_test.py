"""The CLI's stored-asset protocol when replicas disagree, end to end with real servers on loopback:
two dot3d replicas and nginx in front, routing HEAD to replica 0 and every other request to
replica 1. Replica 0 holds the asset and replica 1 does not, so `dot3 render --server` sees HEAD
200, then 404 asset_unknown on the render by id, uploads again (to replica 1), renders by id
again, and writes the same image as an in-process render.
   python3 cli_reupload_test.py DOT3D DOT3
Exits 77 (skipped) only when nginx is not installed (scripts/test installs nginx-light)."""
import hashlib
import os
import shutil
import subprocess
import sys
import time

from cluster import Cluster, free_port, http, NGINX_CONF

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


# HEAD goes to the replica that holds the asset, everything else to the one that does not.
SPLIT = """
  log_format dot3 '$request_method $uri $status $upstream_addr';
  access_log {dir}/split-access.log dot3;
  upstream holder {{ server 127.0.0.1:{p0}; }}
  upstream other {{ server 127.0.0.1:{p1}; }}
  map $request_method $side {{ HEAD holder; default other; }}
  server {{
    listen 127.0.0.1:{port};
    client_max_body_size 64m;
    location / {{
      proxy_pass http://$side;
      proxy_http_version 1.1;
      proxy_set_header Connection "";
      proxy_set_header Host $http_host;
    }}
  }}
"""


def start_split_nginx(cluster, port):
    for d in ("body", "proxy", "fastcgi", "uwsgi", "scgi"):
        os.makedirs(os.path.join(cluster.dir, d), exist_ok=True)
    conf = os.path.join(cluster.dir, "split.conf")
    body = SPLIT.format(dir=cluster.dir, p0=cluster.ports[0], p1=cluster.ports[1], port=port)
    with open(conf, "w") as f:
        # The shared template's own access_log line would log a second, default-format file.
        f.write(NGINX_CONF.format(dir=cluster.dir, body=body).replace(
            "  access_log %s/nginx-access.log;\n" % cluster.dir, ""))
    proc = subprocess.Popen(["nginx", "-p", cluster.dir, "-c", conf, "-e", os.path.join(cluster.dir, "nginx-error.log")],
                            stdout=subprocess.DEVNULL, stderr=open(os.path.join(cluster.dir, "nginx-error.log"), "ab"))
    deadline = time.time() + 10
    while time.time() < deadline:
        if http("GET", "http://127.0.0.1:%d/healthz" % port, timeout=2)[0] == 200:
            return proc
        time.sleep(0.05)
    proc.terminate()
    raise RuntimeError("nginx did not start: " + open(os.path.join(cluster.dir, "nginx-error.log")).read())


def main():
    if not shutil.which("nginx"):
        print("SKIPPED: nginx is not installed (scripts/test installs nginx-light)")
        return 77
    dot3d, dot3 = sys.argv[1], sys.argv[2]
    cluster = Cluster(dot3d, replicas=2, redis=False)
    nginx = None
    try:
        for i in range(2):
            cluster.start_replica(i)
        port = free_port()
        nginx = start_split_nginx(cluster, port)
        url = "http://127.0.0.1:%d" % port

        # The asset: dot3d's sample scene (a mirrored, normal-mapped quad), as a file the CLI reads.
        doc = http("GET", cluster.replica_url(0) + "/v1/samples/mirrored-tiles")[2]
        model = os.path.join(cluster.dir, "tiles.json")
        with open(model, "wb") as f:
            f.write(doc)
        aid = hashlib.sha256(doc).hexdigest()
        status = http("PUT", cluster.replica_url(0) + "/v1/assets/" + aid, doc, "application/json")[0]
        check(status == 201, "replica 0 stores the asset (%d)" % status)
        check(http("HEAD", cluster.replica_url(1) + "/v1/assets/" + aid)[0] == 404, "replica 1 does not hold it")

        out = os.path.join(cluster.dir, "served.png")
        run = subprocess.run([dot3, "render", model, "--server", url, "--size", "40", "--yaw", "20", "-o", out],
                             capture_output=True, text=True, timeout=120)
        check(run.returncode == 0, "dot3 render --server succeeds across the lost asset (exit %d: %s)"
              % (run.returncode, run.stderr.strip()[:300]))

        # What went through nginx, in order: the HEAD (held), the render by id (lost), the upload,
        # the render by id again.
        lines = open(os.path.join(cluster.dir, "split-access.log")).read().split("\n")
        seen = [" ".join(l.split()[:3]) for l in lines if "/v1/" in l]
        want = ["HEAD /v1/assets/%s 200" % aid, "POST /v1/render 404", "PUT /v1/assets/%s 201" % aid,
                "POST /v1/render 200"]
        check(seen == want, "the CLI's requests were HEAD 200, render 404, PUT 201, render 200: %s" % seen)
        check(http("HEAD", cluster.replica_url(1) + "/v1/assets/" + aid)[0] == 200, "replica 1 holds the asset now")

        # The image is the one an in-process render gives (decoded and compared by dot3 diff).
        local = os.path.join(cluster.dir, "local.png")
        run = subprocess.run([dot3, "render", model, "--size", "40", "--yaw", "20", "-o", local],
                             capture_output=True, text=True, timeout=120)
        check(run.returncode == 0, "the in-process render succeeds (%s)" % run.stderr.strip()[:200])
        diff = subprocess.run([dot3, "diff", out, local, "--max-rmse", "0"], capture_output=True, text=True, timeout=60)
        check(diff.returncode == 0, "the served image equals the in-process one (%s)" % (diff.stdout + diff.stderr).strip()[:200])
        with open(out, "rb") as f:
            head = f.read(24)
        size = (int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big"))
        check(head[:8] == b"\x89PNG\r\n\x1a\n" and size == (40, 40), "the answer is a 40x40 PNG (%s)" % (size,))
    finally:
        if nginx:
            nginx.terminate()
            nginx.wait(10)
        if failures or os.environ.get("KEEP"): print(cluster.dir)
        else: cluster.cleanup()
    if failures:
        print("%d check(s) failed" % len(failures))
        return 1
    print("all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
