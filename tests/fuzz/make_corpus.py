#!/usr/bin/env python3
"""Writes the fuzzers' seed corpora into tests/fuzz/corpus/<harness>/ (committed).

Seeds are small valid inputs, taken from the project's own files where one exists, plus a
few near-misses. Harnesses whose first byte selects a mode get one seed per mode.
Run from the repository root: python3 tests/fuzz/make_corpus.py BENCHMARK_DIR EPISODES_JSONL
(a benchmark folder made by aos_make_benchmark and an episode log written by aos_eval).
"""
import json
import os
import struct
import sys

root = os.path.join("tests", "fuzz", "corpus")


def put(harness, name, data):
    folder = os.path.join(root, harness)
    os.makedirs(folder, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def head_lines(path, n):
    with open(path) as f:
        return "".join(f.readline() for _ in range(n))


bench, episodes = sys.argv[1], sys.argv[2]

# Box pairs: selector byte 0 = boxes (yaw or quaternion header), 1 = corners.
yaw = "ax,ay,az,asx,asy,asz,ayaw,bx,by,bz,bsx,bsy,bsz,byaw\n"
put("box_pairs_csv", "yaw", b"\0" + head_lines("docs/examples/pairs_yaw.csv", 6).encode())
put("box_pairs_csv", "yaw_spaces_blank", b"\0" + (yaw + " 0 , 0,0,1,1,1,0.5,0,0,0,2,0.5,1,-1e-3\n\n1e3,0,0,1e-3,1,1,0,1e3,0,0,1e-3,1,1,0\n").encode())
quat = "ax,ay,az,asx,asy,asz,aqw,aqx,aqy,aqz,bx,by,bz,bsx,bsy,bsz,bqw,bqx,bqy,bqz\n"
put("box_pairs_csv", "quaternion", b"\0" + (quat + "0,0,0,1,2,3,1,0,0,0,0.5,0.5,0.5,1,1,1,0.7071067811865476,0,0.7071067811865476,0\n").encode())
put("box_pairs_csv", "corners", b"\1" + head_lines("docs/examples/pytorch3d_1082_corners.csv", 3).encode())
put("box_pairs_csv", "bad_column", b"\0" + (yaw + "0,0,0,1,1,1,0,0.5,0,0,1,1,1\n").encode())

put("box_spec", "yaw", "0.5,0,0,1,1,1,0.3")
put("box_spec", "quaternion", "0,0,0,1,2,3,0.7071067811865476,0,0.7071067811865476,0")
put("box_spec", "negative_size", "0,0,0,-1,1,1,0")

put("samples", "three", head_lines(os.path.join(bench, "samples.jsonl"), 3))
with open(os.path.join(bench, "manifest.json")) as f:
    put("manifest", "manifest.json", f.read())
put("manifest", "minimal", '{"format_version":1,"config_hash":"0123456789abcdef","samples":3}')

put("episode_log", "three", head_lines(episodes, 3))
put("budgets", "paper", "10,30")
put("budgets", "one", "100")

for i, name in enumerate(["benchmark", "detector", "planner"]):
    with open(os.path.join("configs", name + ".yaml")) as f:
        put("configs", name, bytes([i]) + f.read().encode())
put("configs", "planner_short", b"\2" + b"format_version: 1\nseed: 7\nnetwork: {hidden: 8}\na2c: {envs: 4, chunks: 2}\n")
put("configs", "planner_weights", b"\2" + b"a2c: {envs: 4, chunks: 2, category_weights: {Statue: 2, WateringCan: 1.5}}\n")

put("agent_text", "start", b"\1" + b"2.5,3,90,30")
put("agent_text", "start_exp", b"\1" + b"1e0,-0.25,315.5,-30")
put("agent_text", "actions", b"\0" + b"MoveAhead,RotateLeft,LookDown,LookUp,MoveBack,MoveLeft,MoveRight,RotateRight")

# A detector model shrunk to one hidden unit per network (the parser accepts any size).
with open("models/detector.json") as f:
    model = json.load(f)
model["metadata"] = {}
for key in ["classifier", "controller"]:
    mlp = model[key]
    mlp["hidden"] = 1
    mlp["w1"] = mlp["w1"][:1]
    mlp["b1"] = mlp["b1"][:1]
    mlp["w2"] = [row[:1] for row in mlp["w2"]]
put("detector_model", "one_hidden_unit", json.dumps(model, separators=(",", ":")))
# The same with the optional selection rule, trimmed base and box input version 2.
model["selection_within"] = 0.9
model["frame_base_trim"] = 0.05
model["box_input_version"] = 2
for head in model["box_heads"]:
    head["log_weights"] = [[0.0, 0.0, 0.0] for _ in range(7)]
put("detector_model", "version_two", json.dumps(model, separators=(",", ":")))


# A planner model of the smallest shape (docs/formats.md, "Planner model"); selector
# bits: 1 = read as a checkpoint, 2 = recompute the checksum after mutation.
def planner_file(magic, header):
    n = header["network"] if "network" in header else header["model"]["network"]
    count = ((n["features"] * n["visual"] + n["visual"]) + n["targets"] * n["word"] +
             4 * n["hidden"] * (n["visual"] + n["word"] + n["hidden"] + 1) + n["max_steps"] * n["time"] +
             (n["hidden"] + n["time"] + 1) * n["actions"] + (n["hidden"] + n["time"] + 1))
    header = dict(header, arrays=[{"count": count, "name": "parameters"}])
    text = json.dumps(header, separators=(",", ":"), sort_keys=True).encode()
    body = magic + struct.pack("<Q", len(text)) + text + struct.pack("<%df" % count, *([0.25] * count))
    h = 14695981039346656037
    for byte in body:
        h = ((h ^ byte) * 1099511628211) % (1 << 64)
    return body + struct.pack("<Q", h)


model_header = {"config_hash": "3c42e9983dcc7be8", "detector_model_hash": "54ed90f23507eb5b", "encoder_version": 1,
                "env_steps": 0, "format_version": 1, "pretrain_steps": 0, "stage": "init", "stop_action": False,
                "updates": 0, "network": {"actions": 8, "features": 72, "hidden": 1, "max_steps": 1, "targets": 6,
                                          "time": 1, "visual": 1, "word": 1}}
put("planner_model", "model", b"\2" + planner_file(b"AOSPLNR1", model_header))
put("planner_model", "model_raw", b"\0" + planner_file(b"AOSPLNR1", model_header))
put("planner_model", "checkpoint", b"\3" + planner_file(b"AOSPCKP1", {"kind": "a2c", "model": model_header}))

# Item journals (src/common/item_journal.h): the mode byte's bit 0 adds the harness's own
# header, bit 1 recomputes the records' checksums.
def fnv1a_64(data):
    h = 14695981039346656037
    for byte in data:
        h = ((h ^ byte) * 1099511628211) % (1 << 64)
    return h


def journal_record(phase, index, body):
    head = struct.pack("<IIQ", phase, index, len(body))
    rec = head + struct.pack("<Q", fnv1a_64(head)) + body
    return rec + struct.pack("<Q", fnv1a_64(rec))


journal_key = b"fuzz: config 0123456789abcdef"
records = journal_record(0, 0, b"first item") + journal_record(0, 1, b"second") + journal_record(2, 3, b"")
put("item_journal", "whole", b"\0" + b"AOSJRNL2" + struct.pack("<Q", len(journal_key)) + journal_key + records)
put("item_journal", "records", b"\3" + records)
put("item_journal", "torn", b"\1" + records[:-5])
put("item_journal", "other_key", b"\0" + b"AOSJRNL2" + struct.pack("<Q", 5) + b"other" + records)
