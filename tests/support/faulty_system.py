"""The faulty test system: a block (tests/orchestrator/blocks/faulty) that fails as it is told
(a NaN, an exception, a crash... chosen by its `mode` parameter) between the plant and the
guidance, its SSD and the parameter set that picks the mode."""
from pathlib import Path

BLOCK = Path(__file__).parents[1] / "orchestrator" / "blocks" / "faulty"

SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    xmlns:osp="http://opensimulationplatform.com/SSP/OSPAnnotations" name="faulty" version="1.0">
  <ssd:System name="faulty">
    <ssd:Elements>
      <ssd:Component name="plant" source="resources/faulty.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="output"><ssc:Real/></ssd:Connector>
          <ssd:Connector name="mode" kind="parameter"><ssc:Integer/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/nan.ssv"/>
          <ssd:ParameterBinding source="resources/raise.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="guidance" source="resources/guidance.fmu">
        <ssd:Connectors>
          <ssd:Connector name="x" kind="input"><ssc:Real/></ssd:Connector>
        </ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="plant" startConnector="x" endElement="guidance" endConnector="x"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="3">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="0.01"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""

SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="{name}">
  <ssv:Parameters>
    <ssv:Parameter name="mode"><ssv:Integer value="{mode}"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""
