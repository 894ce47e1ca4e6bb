"""A local dot3 cluster for tests and benchmarks: redis-server, N dot3d replicas and nginx in front,
all on 127.0.0.1 free ports, in a temporary directory; every process is stopped on exit."""
import json
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import urllib.error
import urllib.request


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def http(method, url, body=None, content_type=None, timeout=60, headers=None):
    """(status, headers, body bytes); never raises on an HTTP status."""
    req = urllib.request.Request(url, data=body, method=method)
    if content_type:
        req.add_header("Content-Type", content_type)
    for k, v in (headers or {}).items():
        req.add_header(k, v)
    try:
        with urllib.request.urlopen(req, timeout=timeout) as r:
            return r.status, dict(r.headers), r.read()
    except urllib.error.HTTPError as e:
        return e.code, dict(e.headers), e.read()
    except (urllib.error.URLError, ConnectionError, socket.timeout) as e:
        return 0, {}, str(e).encode()


NGINX_CONF = """
daemon off;
worker_processes 1;
pid {dir}/nginx.pid;
error_log {dir}/nginx-error.log warn;
events {{ worker_connections 512; }}
http {{
  access_log {dir}/nginx-access.log;
  client_body_temp_path {dir}/body;
  proxy_temp_path {dir}/proxy;
  fastcgi_temp_path {dir}/fastcgi;
  uwsgi_temp_path {dir}/uwsgi;
  scgi_temp_path {dir}/scgi;
{body}
}}
"""


def nginx_http_block(upstreams, listen):
    """The http{} body of docker/nginx/dot3d.conf with the upstream servers filled in."""
    template = open(os.path.join(os.path.dirname(__file__), "..", "..", "docker", "nginx", "dot3d.conf")).read()
    servers = "\n".join("  server %s max_fails=1 fail_timeout=2s;" % u for u in upstreams)
    return template.replace("  server dot3d:8080 max_fails=1 fail_timeout=2s resolve;", servers) \
                   .replace("listen 8080;", "listen %s;" % listen) \
                   .replace("  resolver 127.0.0.11 valid=5s ipv6=off;\n", "") \
                   .replace("  zone dot3d 64k;\n", "") \
                   .replace("  zone dot3d_assets 64k;\n", "")


class Cluster:
    def __init__(self, dot3d, replicas=2, redis=True, extra_args=(), visibility=3):
        self.dot3d = dot3d
        self.dir = tempfile.mkdtemp(prefix="dot3-cluster-")
        self.visibility = visibility
        self.extra_args = list(extra_args)
        self.redis_port = free_port() if redis else None
        self.redis = None
        self.replicas = {}   # index -> (port, Popen)
        self.ports = [free_port() for _ in range(replicas)]
        self.nginx_port = free_port()
        self.nginx = None

    # --- processes ---
    def start_redis(self):
        self.redis = subprocess.Popen(["redis-server", "--port", str(self.redis_port), "--bind", "127.0.0.1",
                                       "--save", "", "--appendonly", "no", "--dir", self.dir],
                                      stdout=open(os.path.join(self.dir, "redis.log"), "ab"), stderr=subprocess.STDOUT)
        deadline = time.time() + 10
        while time.time() < deadline:
            try:
                socket.create_connection(("127.0.0.1", self.redis_port), 0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise RuntimeError("redis-server did not start")

    def stop_redis(self):
        if self.redis:
            self.redis.terminate()
            self.redis.wait(10)
            self.redis = None

    def start_replica(self, i):
        if i in self.replicas:  # never leave a replica running untracked
            self.kill_replica(i, signal.SIGKILL)
        port = self.ports[i]
        args = [self.dot3d, "--listen", "127.0.0.1:%d" % port, "--replica", "r%d" % i] + self.extra_args
        if self.redis_port:
            args += ["--jobs-redis", "redis://127.0.0.1:%d" % self.redis_port, "--jobs-visibility", str(self.visibility)]
        log = open(os.path.join(self.dir, "dot3d-%d.log" % i), "ab")
        self.replicas[i] = (port, subprocess.Popen(args, stdout=log, stderr=log))
        self.wait_ready(i)

    def kill_replica(self, i, sig=signal.SIGKILL):
        port, proc = self.replicas.pop(i)
        proc.send_signal(sig)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:  # a replica that does not drain is killed, never left behind
            proc.kill()
            proc.wait(10)

    def wait_ready(self, i, timeout=30, expect=200):
        deadline = time.time() + timeout
        while time.time() < deadline:
            if http("GET", self.replica_url(i) + "/readyz", timeout=2)[0] == expect:
                return True
            time.sleep(0.05)
        return False

    def start_nginx(self):
        for d in ("body", "proxy", "fastcgi", "uwsgi", "scgi"):
            os.makedirs(os.path.join(self.dir, d), exist_ok=True)
        conf = os.path.join(self.dir, "nginx.conf")
        upstreams = ["127.0.0.1:%d" % p for p in self.ports]
        with open(conf, "w") as f:
            f.write(NGINX_CONF.format(dir=self.dir, body=nginx_http_block(upstreams, "127.0.0.1:%d" % self.nginx_port)))
        self.nginx = subprocess.Popen(["nginx", "-p", self.dir, "-c", conf, "-e", os.path.join(self.dir, "nginx-error.log")],
                                      stdout=subprocess.DEVNULL, stderr=open(os.path.join(self.dir, "nginx-error.log"), "ab"))
        deadline = time.time() + 10
        while time.time() < deadline:
            if http("GET", self.url + "/healthz", timeout=2)[0] == 200:
                return
            time.sleep(0.05)
        raise RuntimeError("nginx did not start: " + open(os.path.join(self.dir, "nginx-error.log")).read())

    def start(self):
        if self.redis_port:
            self.start_redis()
        for i in range(len(self.ports)):
            self.start_replica(i)
        self.start_nginx()
        return self

    def stop(self):
        for i in list(self.replicas):
            self.kill_replica(i, signal.SIGTERM)
        if self.nginx:
            self.nginx.terminate()
            self.nginx.wait(10)
        self.stop_redis()

    def cleanup(self):
        self.stop()
        shutil.rmtree(self.dir, ignore_errors=True)

    def log(self, i):
        return open(os.path.join(self.dir, "dot3d-%d.log" % i), errors="replace").read()

    # --- addresses and calls ---
    @property
    def url(self):
        return "http://127.0.0.1:%d" % self.nginx_port

    def replica_url(self, i):
        return "http://127.0.0.1:%d" % self.ports[i]

    def metric(self, i, name, labels=""):
        status, _, body = http("GET", self.replica_url(i) + "/metrics", timeout=5)
        total = 0.0
        for line in body.decode().splitlines():
            if line.startswith(name) and labels in line and not line.startswith("#"):
                total += float(line.rsplit(" ", 1)[1])
        return total

    def redis_command(self, *args):
        """One Redis command over RESP on a fresh socket (fast enough to poll in a tight loop)."""
        with socket.create_connection(("127.0.0.1", self.redis_port), 5) as s:
            s.sendall(("*%d\r\n" % len(args)).encode() + b"".join(
                b"$%d\r\n%s\r\n" % (len(a.encode()), a.encode()) for a in args))
            f = s.makefile("rb")

            def read():
                line = f.readline().rstrip(b"\r\n")
                kind, rest = line[:1], line[1:]
                if kind in (b"+", b"-"):
                    return rest.decode()
                if kind == b":":
                    return int(rest)
                if kind == b"$":
                    n = int(rest)
                    return None if n < 0 else f.read(n + 2)[:-2].decode(errors="replace")
                if kind == b"*":
                    n = int(rest)
                    return None if n < 0 else [read() for _ in range(n)]
                raise RuntimeError("bad RESP: %r" % line)
            return read()

    def pending(self, consumer):
        """The job ids a consumer took from the stream and has not acknowledged."""
        jobs = []
        for entry in self.redis_command("XPENDING", "dot3:jobs", "dot3d", "-", "+", "100", consumer) or []:
            for message_id, fields in self.redis_command("XRANGE", "dot3:jobs", entry[0], entry[0]) or []:
                jobs += [fields[k + 1] for k in range(0, len(fields), 2) if fields[k] == "id"]
        return jobs

    def holds_a_job(self, consumer):
        return bool(self.redis_command("XPENDING", "dot3:jobs", "dot3d", "-", "+", "1", consumer))

    def submit(self, doc, base=None, key=None):
        # A 502 is a replica that died with the request in flight (nginx does not resend a POST
        # that reached a replica): the client tries again with the same Idempotency-Key, so a
        # submission that did reach Redis is not made twice.
        for attempt in range(4):
            status, headers, body = http("POST", (base or self.url) + "/v1/jobs", json.dumps(doc).encode(), "application/json",
                                         headers={"Idempotency-Key": key} if key else None)
            if status not in (0, 502, 503):
                break
            time.sleep(0.2)
        if status != 202:
            raise RuntimeError("submit: %d %s" % (status, body[:200]))
        return json.loads(body)["id"]

    def job(self, job_id, base=None):
        status, _, body = http("GET", (base or self.url) + "/v1/jobs/" + job_id, timeout=10)
        return json.loads(body) if status == 200 else {"status": "http %d" % status}
