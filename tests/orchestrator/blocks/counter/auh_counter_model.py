"""A test model with Integer, Boolean and Real values: count = count_in + increment, odd =
count is odd, odd_seen = odd_in, level = level_in + h at each step; all zero at the start."""


class CounterModel:
    def __init__(self, params):
        self.params = params
        self.states = {}
        self.outputs = {"count": 0, "odd": False, "odd_seen": False, "level": 0.0}

    def start(self, inputs):
        self.outputs.update(count=0, odd=False, odd_seen=False, level=0.0)

    def step(self, inputs, h):
        count = inputs["count_in"] + self.params["increment"]
        self.outputs.update(count=count, odd=count % 2 == 1, odd_seen=inputs["odd_in"],
                            level=inputs["level_in"] + h)

    def set_parameter(self, name, value):
        self.params[name] = value
