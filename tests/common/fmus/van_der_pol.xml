<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="VanDerPol" guid="{5f3a41c2-8e0b-4d6c-9a27-van-der-pol}" description="A Van der Pol oscillator, Model Exchange only" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="VanDerPol" canNotUseMemoryManagementFunctions="true"/>
  <DefaultExperiment startTime="0" stopTime="20"/>
  <ModelVariables>
    <ScalarVariable name="x0" valueReference="0" causality="output" variability="continuous" initial="exact" description="the first state">
      <Real start="2"/>
    </ScalarVariable>
    <ScalarVariable name="der(x0)" valueReference="1" causality="local" variability="continuous" initial="calculated">
      <Real derivative="1"/>
    </ScalarVariable>
    <ScalarVariable name="x1" valueReference="2" causality="output" variability="continuous" initial="exact" description="the second state">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="der(x1)" valueReference="3" causality="local" variability="continuous" initial="calculated">
      <Real derivative="3"/>
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="the damping">
      <Real start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="3" dependencies="3"/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="1 3"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies="1 3 5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
