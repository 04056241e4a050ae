"""The liftmpc Python package against a real liftmpc-service process (UDP loopback).
Domain ids: 63 (service), 64 (no service). Run by ctest (tests/python/CMakeLists.txt):
    LIFTMPC_SERVICE=... LIFTMPC_EXAMPLES=... PYTHONPATH=<build>/python python3 -m unittest -v
"""
import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import numpy as np

import liftmpc

SERVICE = os.environ["LIFTMPC_SERVICE"]
EXAMPLES = os.environ["LIFTMPC_EXAMPLES"]
VERSION = os.environ.get("LIFTMPC_VERSION", "")
DOMAIN = 63
NO_SERVICE_DOMAIN = 64


class ServiceProcess:
    def __init__(self, domain):
        self.log = tempfile.NamedTemporaryFile(prefix="liftmpc-service-", suffix=".log", delete=False)
        self.proc = subprocess.Popen([SERVICE, "--domain", str(domain), "--transport", "udp", "--stats-period", "0"],
                                     stdout=self.log, stderr=self.log)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if "ready" in self.text():
                return
            if self.proc.poll() is not None:
                raise RuntimeError("liftmpc-service exited: " + self.text())
            time.sleep(0.05)
        raise RuntimeError("liftmpc-service not ready: " + self.text())

    def text(self):
        with open(self.log.name, encoding="utf-8", errors="replace") as f:
            return f.read()

    def stop(self):
        self.proc.send_signal(signal.SIGINT)
        rc = self.proc.wait(timeout=20)
        os.unlink(self.log.name)
        return rc


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.service = ServiceProcess(DOMAIN)
        cls.client = liftmpc.Client(DOMAIN, transport="udp", timeout=10.0)
        cls.chain = liftmpc.load_definition(os.path.join(EXAMPLES, "chain4.json"))

    @classmethod
    def tearDownClass(cls):
        cls.client.close()
        assert cls.service.stop() == 0, "liftmpc-service did not stop cleanly"

    def test_version(self):
        self.assertEqual(liftmpc.__version__, VERSION)

    def test_define_from_dict_and_solve_with_numpy(self):
        d = dict(self.chain, id="py_dict")
        st = self.client.define(d)
        self.assertEqual(st["code"], "ACCEPTED")
        nx, nu, N = st["dims"]["nx"], st["dims"]["nu"], st["dims"]["N"]
        self.assertEqual((nx, N), (len(d["x_init"]), d["N"]))
        x0 = np.array(d["x_init"])
        sol = self.client.solve("py_dict", x0)
        self.assertTrue(sol.ok, sol.message)
        self.assertIsInstance(sol.u0, np.ndarray)
        self.assertEqual(sol.u0.shape, (nu,))
        self.assertEqual(sol.U.shape, (N, nu))
        self.assertEqual(sol.X.shape, (N + 1, nx))
        self.assertTrue(np.all(np.isfinite(sol.X)))
        np.testing.assert_allclose(sol.X[0], x0, atol=1e-9)  # the embedded initial state
        np.testing.assert_array_equal(sol.u0, sol.U[0])
        self.assertGreater(sol.stats["feedback_us"], 0.0)
        # a list and a float32 array work too; the sequence numbers increase
        sol2 = self.client.solve("py_dict", x0.astype(np.float32).tolist())
        self.assertGreater(sol2.sequence, sol.sequence)
        self.assertEqual(self.client.remove("py_dict")["code"], "REMOVED")

    def test_define_from_file_and_json_text(self):
        path = os.path.join(EXAMPLES, "delta_robot.json")
        st = self.client.define(path)
        self.assertEqual(st["code"], "ACCEPTED")
        self.assertEqual(st["dims"]["nx"], 18)
        with open(path, encoding="utf-8") as f:
            text = f.read()
        self.assertEqual(self.client.define(text)["code"], "ACCEPTED")  # a redefinition
        self.assertEqual(self.client.remove(st["ocp_id"])["code"], "REMOVED")

    def test_rejected_definition_names_the_field(self):
        d = dict(self.chain, id="py_bad", N=0)
        with self.assertRaises(liftmpc.DefinitionError) as cm:
            self.client.define(d)
        e = cm.exception
        self.assertEqual(e.code, "REJECTED")
        self.assertEqual(e.ocp_id, "py_bad")
        self.assertIn("N", [f for f, _ in e.errors])
        self.assertIsInstance(e, liftmpc.Error)
        self.assertIsInstance(e, ValueError)
        # every error, each with its field
        d = dict(self.chain, id="py_bad2", N=0, Ts=-1.0)
        with self.assertRaises(liftmpc.DefinitionError) as cm:
            self.client.define(d)
        fields = [f for f, _ in cm.exception.errors]
        self.assertIn("N", fields)
        self.assertIn("Ts", fields)
        self.assertTrue(all(r for _, r in cm.exception.errors), cm.exception.errors)

    def test_malformed_json_names_the_key(self):
        d = dict(self.chain, id="py_badjson", N="twenty")
        with self.assertRaises(liftmpc.DefinitionError) as cm:
            self.client.define(d)
        self.assertEqual(cm.exception.code, "INVALID_JSON")
        self.assertEqual(cm.exception.field, "N")
        d = dict(self.chain, id="py_badkey", no_such_key=1)
        with self.assertRaises(liftmpc.DefinitionError) as cm:
            self.client.define(d)
        self.assertIn("no_such_key", cm.exception.field)

    def test_nonfinite_values_reach_the_validation(self):
        d = json.loads(json.dumps(self.chain))
        d["id"] = "py_nan"
        d["Ts"] = float("nan")
        with self.assertRaises(liftmpc.DefinitionError) as cm:
            self.client.define(d)
        self.assertEqual(cm.exception.code, "REJECTED")
        self.assertEqual(cm.exception.field, "Ts")

    def test_solve_errors_are_exceptions_with_the_field(self):
        d = dict(self.chain, id="py_err")
        self.client.define(d)
        with self.assertRaises(liftmpc.SolveError) as cm:
            self.client.solve("py_err", np.zeros(3))
        self.assertEqual(cm.exception.status, "INVALID_INPUT")
        self.assertEqual(cm.exception.field, "x0")
        sol = self.client.solve("py_err", np.zeros(3), check=False)
        self.assertEqual(sol.status, "INVALID_INPUT")
        self.assertEqual(sol.u0.shape, (0,))  # an error answer carries no stale data
        with self.assertRaises(liftmpc.SolveError) as cm:
            self.client.solve("py_nosuch", np.zeros(3))
        self.assertEqual(cm.exception.status, "UNKNOWN_OCP")
        with self.assertRaises(ValueError):
            self.client.solve("py_err", np.zeros((2, 2)))
        with self.assertRaises(ValueError):
            self.client.solve("py_err", "abc")
        self.client.remove("py_err")

    def test_subscribe_with_a_callback(self):
        d = dict(self.chain, id="py_sub")
        self.client.define(d)
        got = []
        cv = threading.Condition()

        def cb(s):
            with cv:
                got.append(s)
                cv.notify_all()

        def boom(_):
            raise RuntimeError("a failing callback does not stop the others")

        reported = []
        old_hook = sys.unraisablehook
        sys.unraisablehook = lambda u: reported.append(u.exc_value)
        self.addCleanup(setattr, sys, "unraisablehook", old_hook)
        x0 = np.array(d["x_init"])
        with self.client.subscribe("py_sub", cb) as sub, self.client.subscribe("py_sub", boom):
            self.assertTrue(sub.active)
            time.sleep(0.5)  # let the new reader match
            seqs = [self.client.solve("py_sub", x0).sequence for _ in range(3)]
            with cv:
                cv.wait_for(lambda: len(got) >= 3, timeout=10)
        self.assertFalse(sub.active)
        self.assertEqual([s.sequence for s in got][-3:], seqs)
        self.assertTrue(all(isinstance(s.u0, np.ndarray) for s in got))
        self.assertTrue(reported and all(isinstance(e, RuntimeError) for e in reported), reported)
        n = len(got)
        self.client.solve("py_sub", x0)
        time.sleep(0.3)
        self.assertEqual(len(got), n)  # cancelled: no more calls
        self.client.remove("py_sub")

    def test_remove_of_an_unknown_id_says_so(self):
        st = self.client.remove("py_never_defined")
        self.assertEqual(st["code"], "REMOVED")
        self.assertIn("was not defined", st["message"])


class NoServiceTest(unittest.TestCase):
    def test_timeouts_are_exceptions(self):
        with liftmpc.Client(NO_SERVICE_DOMAIN, transport="udp", timeout=0.3) as c:
            self.assertFalse(c.wait_for_service(0.2))
            t0 = time.monotonic()
            with self.assertRaises(liftmpc.TimeoutError) as cm:
                c.solve("x", [0.0])
            self.assertLess(time.monotonic() - t0, 5.0)
            self.assertIn(str(NO_SERVICE_DOMAIN), str(cm.exception))
            self.assertIsInstance(cm.exception, liftmpc.Error)

    def test_bad_arguments(self):
        with self.assertRaises(ValueError):
            liftmpc.Client(NO_SERVICE_DOMAIN, transport="carrier-pigeon")
        with self.assertRaises(liftmpc.Error):
            liftmpc.Client(999)
        with liftmpc.Client(NO_SERVICE_DOMAIN, transport="udp") as c:
            with self.assertRaises(TypeError):
                c.subscribe("x", 42)
            with self.assertRaises(TypeError):
                c.define(42)


if __name__ == "__main__":
    unittest.main()
