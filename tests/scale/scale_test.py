"""Scale-out, end to end with real servers on loopback: redis-server, three dot3d replicas sharing
async jobs through Redis, nginx in front (docker/nginx/dot3d.conf).
   python3 scale_test.py DOT3D
Exits 77 (skipped) only when redis-server or nginx is not installed (scripts/test installs them)."""
import concurrent.futures
import hashlib
import json
import shutil
import signal
import sys
import time

from cluster import Cluster, http

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


def doc_for(base, i, size):
    d = dict(base)
    d["camera"] = {"yaw": i * 7 % 360, "pitch": 10}
    d["output"] = {"width": size, "height": size}
    return d


# One triangle whose scene name is a number: invalid glTF that viewers (and dot3) render anyway.
LENIENT_GLTF = json.dumps({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0], "name": 42}],
    "nodes": [{"mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [
        {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
        {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "buffers": [{"byteLength": 42, "uri": "data:application/octet-stream;base64,"
                 "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA"}]})


def wait_all(cluster, ids, timeout):
    deadline = time.time() + timeout
    states = {}
    while time.time() < deadline:
        pending = [i for i in ids if states.get(i, {}).get("status") not in ("done", "failed", "cancelled")]
        if not pending:
            break
        with concurrent.futures.ThreadPoolExecutor(8) as pool:
            for i, s in zip(pending, pool.map(cluster.job, pending)):
                states[i] = s
        time.sleep(0.2)
    return states


def main():
    if not shutil.which("redis-server") or not shutil.which("nginx"):
        print("SKIPPED: redis-server or nginx is not installed (scripts/test installs redis-server and nginx-light)")
        return 77
    dot3d = sys.argv[1]
    cluster = Cluster(dot3d, replicas=3, visibility=3, extra_args=["--queue", "64"])
    try:
        cluster.start()
        # The jobs render dot3d's own sample scene (a mirrored, normal-mapped quad).
        base = json.loads(http("GET", cluster.replica_url(0) + "/v1/samples/mirrored-tiles")[2])
        check(all(http("GET", cluster.replica_url(i) + "/readyz")[0] == 200 for i in range(3)), "three replicas are ready")

        # 1. Renders through nginx spread over the replicas, byte-identical to a direct render.
        same = True
        for i in range(12):
            body = json.dumps(doc_for(base, i, 48)).encode()
            via = http("POST", cluster.url + "/v1/render", body, "application/json")
            direct = http("POST", cluster.replica_url(0) + "/v1/render", body, "application/json")
            same = same and via[0] == 200 and via[2] == direct[2] and via[2][:4] == b"\x89PNG"
        check(same, "12 renders through nginx equal direct renders byte for byte")
        served = [cluster.metric(i, "dot3_requests_total", 'route="/v1/render",status="200"') for i in range(3)]
        check(served[1] > 0 and served[2] > 0, "nginx spread the renders over the replicas %s" % served)

        # 1b. Stored assets: PUT through nginx by id, rendered through nginx on every later request
        # (nginx hashes the id to one replica); the replica holding it restarts empty and answers
        # 404 asset_unknown; the client uploads again and renders by id again.
        asset_doc = json.dumps(doc_for(base, 5, 32)).encode()
        aid = hashlib.sha256(asset_doc).hexdigest()
        status, _, body = http("PUT", cluster.url + "/v1/assets/" + aid, asset_doc, "application/json")
        check(status == 201 and json.loads(body).get("id") == aid, "an asset PUT through nginx is stored (%d)" % status)
        renders = [http("POST", cluster.url + "/v1/render?size=24&yaw=%d&asset=%s" % (i, aid)) for i in range(9)]
        renders += [http("GET", cluster.url + "/v1/assets/%s/render?size=24&yaw=%d" % (aid, i)) for i in range(3)]
        check(all(r[0] == 200 and r[2][:4] == b"\x89PNG" for r in renders),
              "12 renders by id through nginx all found it %s" % [r[0] for r in renders])
        holders = [i for i in range(3) if http("GET", cluster.replica_url(i) + "/v1/assets/" + aid)[0] == 200]
        check(len(holders) == 1, "exactly one replica holds it %s" % holders)
        if holders:
            cluster.start_replica(holders[0])  # killed and started again: its store is empty
            status, _, body = http("POST", cluster.url + "/v1/render?size=24&asset=" + aid)
            code = json.loads(body).get("error", {}).get("code") if status == 404 else None
            check(status == 404 and code == "asset_unknown",
                  "after its replica restarted, a render by id is 404 asset_unknown (%d %s)" % (status, code))
            status = http("PUT", cluster.url + "/v1/assets/" + aid, asset_doc, "application/json")[0]
            check(status == 201, "the client uploads it again (%d)" % status)
            again = http("POST", cluster.url + "/v1/render?size=24&yaw=0&asset=" + aid)
            check(again[0] == 200 and again[2] == renders[0][2], "and renders it by id again, the same bytes")

        # 2. 200 async jobs through nginx; one replica is killed while it renders.
        # (384x384 with MSAA: tens of milliseconds a job, so the queue lasts while r1 is killed.)
        docs = [doc_for(base, i, 384) for i in range(200)]
        submitter = concurrent.futures.ThreadPoolExecutor(8)
        submitted = submitter.map(lambda i: cluster.submit(docs[i], key="scale-test-%d" % i), range(200))
        # Kill r1 while it holds a job: its pending entries in the consumer group (XPENDING) are
        # the jobs it took and had not acknowledged; read again after the kill, they are exactly
        # the jobs it died working on (a job finished just before the kill is tried again).
        victims = []
        for attempt in range(5):
            deadline = time.time() + 20
            while time.time() < deadline and not cluster.holds_a_job("r1"):
                time.sleep(0.001)
            cluster.kill_replica(1, signal.SIGKILL)
            victims = cluster.pending("r1")
            if victims or attempt == 4:
                break
            cluster.start_replica(1)
        ids = list(submitted)
        submitter.shutdown()
        check(len(set(ids)) == 200, "200 jobs accepted through nginx")
        replay = cluster.submit(docs[7], cluster.replica_url(2), key="scale-test-7")
        check(replay == ids[7], "a resubmission with the same Idempotency-Key, to another replica, names the same job")
        check(len(cluster.redis_command("KEYS", "dot3:job:*") or []) == 200,
              "Redis holds exactly 200 jobs (no duplicate from a retried submission)")
        check(bool(victims), "replica r1 was killed (SIGKILL) while it rendered a job")
        victim = victims[0] if victims else None
        print("killed r1 while it rendered job %s" % victim, flush=True)
        states = wait_all(cluster, ids, 150)
        done = [i for i in ids if states.get(i, {}).get("status") == "done"]
        check(len(done) == 200, "every job finished after the kill: %d/200 done" % len(done))
        check(all(states[i].get("completions") == 1 for i in done), "each job completed exactly once (completions == 1)")
        retaken = [i for i in done if states[i].get("attempts", 0) >= 2]
        check(victim in retaken, "the killed replica's job was taken again by another (attempts %s, finished by %s)"
              % (states.get(victim, {}).get("attempts"), states.get(victim, {}).get("replica")))
        check(all(states[i].get("replica") in ("r0", "r2") for i in retaken), "retaken jobs finished on live replicas")
        # Results are right: the retaken ones and a sample, against direct synchronous renders.
        sample_ids = sorted(set(retaken) | set(ids[::20]))
        right = True
        for i in sample_ids:
            got = http("GET", cluster.url + "/v1/jobs/" + i + "/result")
            want = http("POST", cluster.replica_url(0) + "/v1/render", json.dumps(docs[ids.index(i)]).encode(), "application/json")
            right = right and got[0] == 200 and got[2] == want[2]
        check(right, "%d results (every retaken job and a sample) equal direct renders" % len(sample_ids))

        # 3. The killed replica restarts and takes work again.
        if 1 not in cluster.replicas:
            cluster.start_replica(1)
        more = [cluster.submit(doc_for(base, 300 + i, 32)) for i in range(24)]
        states = wait_all(cluster, more, 90)
        check(all(states.get(i, {}).get("status") == "done" for i in more), "24 more jobs done after r1 rejoined")
        check(cluster.metric(1, "dot3_jobs_rendered_total") > 0, "the restarted r1 rendered some of them (%d)" %
              cluster.metric(1, "dot3_jobs_rendered_total"))
        # A job's notes (what the render ignored) travel through Redis: in its status and on its result.
        status, _, body = http("POST", cluster.url + "/v1/jobs?size=32", LENIENT_GLTF.encode(), "model/gltf+json")
        check(status == 202, "a glTF with a scene name of 42 is accepted as a job (%d)" % status)
        noted = json.loads(body)["id"] if status == 202 else ""
        state = wait_all(cluster, [noted], 60).get(noted, {})
        note = "error /scenes/0/name: name must be a string, not 42"
        check(state.get("status") == "done" and note in state.get("notes", []),
              "its status lists the note %r (%s)" % (note, state.get("notes")))
        _, headers, _ = http("GET", cluster.url + "/v1/jobs/" + noted + "/result")
        check(note in json.loads(headers.get("X-Dot3-Notes", "[]")), "its result's X-Dot3-Notes has it too")

        # 4. Redis restarts: the replicas say not ready, then recover on their own.
        cluster.stop_redis()
        deadline = time.time() + 10
        while time.time() < deadline and not all(http("GET", cluster.replica_url(i) + "/readyz", timeout=2)[0] == 503 for i in range(3)):
            time.sleep(0.1)
        status, _, body = http("GET", cluster.replica_url(0) + "/readyz")
        check(status == 503 and b"job store" in body, "with Redis down, /readyz is 503 naming the job store")
        status, _, body = http("POST", cluster.url + "/v1/jobs", json.dumps(docs[0]).encode(), "application/json")
        check(status == 503, "with Redis down, POST /v1/jobs is 503 (%d)" % status)
        check(http("POST", cluster.url + "/v1/render", json.dumps(docs[0]).encode(), "application/json")[0] == 200,
              "with Redis down, synchronous renders still work")
        cluster.start_redis()
        check(all(cluster.wait_ready(i, 20) for i in range(3)), "after Redis restarts every replica is ready again")
        last = cluster.submit(doc_for(base, 999, 32))
        check(wait_all(cluster, [last], 30).get(last, {}).get("status") == "done", "and a new job completes")
    finally:
        if failures:
            for i in range(3):
                try:
                    print("--- r%d log tail ---\n" % i + cluster.log(i)[-1500:])
                except Exception:
                    pass
        cluster.cleanup()
    print("%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
