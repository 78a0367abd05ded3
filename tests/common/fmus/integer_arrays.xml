<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="IntegerArrays" instantiationToken="{integer-arrays}">
  <CoSimulation modelIdentifier="IntegerArrays"/>
  <ModelVariables>
    <Int32 name="k" valueReference="1" causality="parameter" variability="fixed" start="1 2 3">
      <Dimension start="3"/>
    </Int32>
    <Int32 name="u" valueReference="2" causality="input" variability="discrete" start="0 0">
      <Dimension start="2"/>
    </Int32>
    <Int32 name="n" valueReference="3" causality="output" variability="discrete">
      <Dimension start="3"/>
    </Int32>
    <Int64 name="v" valueReference="4" causality="output" variability="discrete">
      <Dimension start="2"/>
    </Int64>
    <UInt8 name="w" valueReference="5" causality="output" variability="discrete">
      <Dimension start="2"/>
    </UInt8>
    <Boolean name="flags" valueReference="6" causality="output" variability="discrete">
      <Dimension start="2"/>
    </Boolean>
    <Boolean name="b" valueReference="7" causality="input" variability="discrete" start="false true">
      <Dimension start="2"/>
    </Boolean>
    <Boolean name="nb" valueReference="8" causality="output" variability="discrete">
      <Dimension start="2"/>
    </Boolean>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="4"/>
    <Output valueReference="5"/>
    <Output valueReference="6"/>
    <Output valueReference="8"/>
  </ModelStructure>
</fmiModelDescription>
