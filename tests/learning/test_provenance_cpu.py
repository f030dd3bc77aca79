"""The machine record names the CPU closely enough to tell why a rerun differs
(provenance.cpu_isa): family/model/stepping, vector width, torch's kernels, and any
variable that pins them."""
from __future__ import annotations

from push_learning.evaluation import provenance

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 25
model\t\t: 17
model name\t: AMD EPYC
stepping\t: 1
flags\t\t: fpu sse4_2 avx avx2 avx512f avx512bw

processor\t: 1
vendor_id\t: SomeoneElse
"""


def test_the_first_processor_is_described(monkeypatch):
    monkeypatch.setenv('ONEDNN_MAX_CPU_ISA', 'AVX2')
    monkeypatch.delenv('ATEN_CPU_CAPABILITY', raising=False)
    isa = provenance.cpu_isa(CPUINFO)
    assert (isa['vendor'], isa['family'], isa['model'], isa['stepping']) == ('AuthenticAMD', '25', '17', '1')
    assert isa['widest_vector_extension'] == 'avx512f'
    assert isa['pinned_by'] == {'ONEDNN_MAX_CPU_ISA': 'AVX2'}
    assert isa['torch_cpu_capability']


def test_an_avx2_machine_and_a_missing_cpuinfo():
    assert provenance.cpu_isa('flags : sse4_2 avx avx2\n')['widest_vector_extension'] == 'avx2'
    assert provenance.cpu_isa('')['family'] is None


def test_cpu_kind_tells_records_apart():
    old = {'cpu_model': 'AMD EPYC'}
    isa = provenance.cpu_isa(CPUINFO)
    new = {'cpu_model': 'AMD EPYC', 'cpu_isa': isa}
    pinned = {'cpu_model': 'AMD EPYC', 'cpu_isa': {**isa, 'pinned_by': {'ONEDNN_MAX_CPU_ISA': 'AVX2'}}}
    kinds = {provenance.cpu_kind(m) for m in (old, new, pinned)}
    assert len(kinds) == 3
    assert 'not recorded' in provenance.cpu_kind(old) and 'family 25 model 17' in provenance.cpu_kind(new)


def test_a_run_record_has_it():
    assert 'cpu_isa' in provenance.machine(1)
