"""The probe test model: trivial equations whose values are held as types other than the
interface's (an int in a Real output and in a Real local, a float in an Integer output, an
int in a Boolean output), so that tests see what the shared glue hands pythonfmu."""

WIDE_FACTOR = 2 ** 31   # wide = n * WIDE_FACTOR + steps: beyond 2**53, where float() rounds


class ProbeModel:
    def __init__(self, params):
        if params["gain"] != params["gain"]:
            raise ValueError(f"parameter gain = {params['gain']!r}: must be a number")
        self.params = params
        self.states = {"k": 0}
        self.outputs = {}

    def start(self, inputs):
        self.states["k"] = 0
        self._evaluate(inputs)

    def step(self, inputs, h):
        self.states["k"] += 1
        self._evaluate(inputs)

    def _evaluate(self, inputs):
        k, params = self.states["k"], self.params
        self.outputs.update(
            y=params["gain"] * inputs["a"] + params["offset"], z=inputs["b"], steps=k,
            n_out=float(inputs["n"] + k), flag_out=1 if inputs["flag"] else 0,
            wide=inputs["n"] * WIDE_FACTOR + k)

    def set_parameter(self, name, value):
        self.params[name] = value
