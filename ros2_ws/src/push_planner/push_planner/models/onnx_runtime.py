"""A trained model's forward pass run by ONNX Runtime instead of torch (an extension,
off by default: PlannerConfig.inference_runtime).

Why: a stage-2 decision runs CAP once on a (1, 2, 64, 64) crop pair and FDE once on N
candidates. At those sizes torch's per-operator dispatch, not the arithmetic, is most
of CAP's time (the shipped CAP, batch 1, one thread of the AMD EPYC: 0.67 ms in torch,
0.16 ms for the same graph in ONNX Runtime; benchmark_decision's "CAP forward +
sampling" stage falls from ~1.1 to ~0.4 ms). The outputs are the same function
evaluated in float32 by other kernels: they differ from torch's by ~1e-7, so one
decision picks another candidate only where two scores tie that closely; over an
episode the chosen pushes' 1e-7 m differences part the simulated trajectories, which
docs/evaluation.md measures trial by trial.

`OnnxRuntimeModel(module, example_inputs)` exports `module` (in eval mode, so dropout
is off) to an in-memory ONNX graph once and then stands in for it: calling it runs the
graph on one intra-op thread (the planner's one-core budget) and returns what the
module returns (a tensor, or a dataclass of tensors such as GaussianMixture); every
other attribute (`config`, `input_fields`, `frame`, ...) is the module's own.
`onnx_runtime_model` keeps one per module, so that planners built on the same loaded
models (the planner node builds one to warm up, then one for its camera) share the
session that the warm-up ran.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io
import warnings
import weakref

import numpy as np
import torch

INSTALL_HINT = 'pip install onnx onnxruntime (requirements.txt pins both)'


def _require_onnxruntime():
    try:
        import onnxruntime
    except ImportError as error:
        raise RuntimeError(f'inference_runtime onnxruntime needs the onnxruntime package: {INSTALL_HINT} '
                           f'({error})') from None
    return onnxruntime


class _FlatOutputs(torch.nn.Module):
    """The module with its outputs as a flat tuple of tensors (what ONNX can export)."""

    def __init__(self, module):
        super().__init__()
        self.module = module

    def forward(self, *inputs):
        out = self.module(*inputs)
        if dataclasses.is_dataclass(out):
            return tuple(getattr(out, field.name) for field in dataclasses.fields(out))
        return out


@contextlib.contextmanager
def _evaluating(module: torch.nn.Module):
    """`module` in eval mode (dropout off) and without autograd, as it was afterwards."""
    was_training = module.training
    module.eval()
    try:
        with torch.no_grad():
            yield module
    finally:
        module.train(was_training)


def export_onnx(module: torch.nn.Module, example_inputs, dynamic_batch: bool = True):
    """(the ONNX graph as bytes, the dataclass type the module returns or None for a
    tensor) of `module` in eval mode; `dynamic_batch`: the first axis of every input and
    output may change size between calls."""
    flat = _FlatOutputs(module).eval()
    with _evaluating(module):
        probe = module(*example_inputs)
        output_type = type(probe) if dataclasses.is_dataclass(probe) else None
        count = len(dataclasses.fields(probe)) if output_type else 1
        input_names = [f'input{i}' for i in range(len(example_inputs))]
        output_names = [f'output{i}' for i in range(count)]
        axes = {name: {0: 'batch'} for name in input_names + output_names} if dynamic_batch else None
        buffer = io.BytesIO()
        try:
            with warnings.catch_warnings():
                # The models' shape checks are Python conditions on the example's shape; the
                # tracer warns that they become constants, which is what they are meant to be.
                warnings.simplefilter('ignore')
                torch.onnx.export(flat, tuple(example_inputs), buffer, input_names=input_names,
                                  output_names=output_names, dynamic_axes=axes, opset_version=17, dynamo=False)
        except (ImportError, torch.onnx.OnnxExporterError) as error:
            raise RuntimeError(f'exporting {type(module).__name__} to ONNX needs the onnx package: {INSTALL_HINT} '
                               f'({error})') from None
    return buffer.getvalue(), output_type


class OnnxRuntimeModel:
    """Stands in for a trained torch module; its forward pass runs in ONNX Runtime."""

    def __init__(self, module: torch.nn.Module, example_inputs, dynamic_batch: bool = True,
                 threads: int = 1):
        onnxruntime = _require_onnxruntime()
        if threads < 1:
            raise ValueError(f'threads must be >= 1, got {threads}')
        self.module = module
        graph, self._output_type = export_onnx(module, example_inputs, dynamic_batch)
        options = onnxruntime.SessionOptions()
        options.intra_op_num_threads = threads
        options.inter_op_num_threads = 1
        options.graph_optimization_level = onnxruntime.GraphOptimizationLevel.ORT_ENABLE_ALL
        self.session = onnxruntime.InferenceSession(graph, options, providers=['CPUExecutionProvider'])
        self._input_names = [i.name for i in self.session.get_inputs()]

    def __call__(self, *inputs):
        if len(inputs) != len(self._input_names):
            raise TypeError(f'{type(self.module).__name__} takes {len(self._input_names)} inputs, got {len(inputs)}')
        feed = {name: np.ascontiguousarray(torch.as_tensor(value, dtype=torch.float32).numpy())
                for name, value in zip(self._input_names, inputs)}
        outputs = [torch.from_numpy(array) for array in self.session.run(None, feed)]
        return self._output_type(*outputs) if self._output_type is not None else outputs[0]

    def __getattr__(self, name):
        # Only reached for what the wrapper lacks: the module's config, fields, frame...
        return getattr(self.__dict__['module'], name)


_SHARED: "weakref.WeakKeyDictionary[torch.nn.Module, OnnxRuntimeModel]" = weakref.WeakKeyDictionary()


def onnx_runtime_model(module: torch.nn.Module, example_inputs, dynamic_batch: bool = True) -> OnnxRuntimeModel:
    """The OnnxRuntimeModel of `module`, built on the first call and shared after it (as
    long as the module lives)."""
    if module not in _SHARED:
        _SHARED[module] = OnnxRuntimeModel(module, example_inputs, dynamic_batch)
    return _SHARED[module]
