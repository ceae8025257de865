<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Toy" guid="@GUID@" generationTool="gcc by hand" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Toy" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="T" valueReference="0" causality="parameter" variability="fixed">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="x0" valueReference="1" causality="parameter" variability="fixed">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="u" valueReference="2" causality="input">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="3" causality="output" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="kind" valueReference="4" causality="parameter" variability="fixed">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="fail_at_step" valueReference="5" causality="parameter" variability="fixed">
      <Integer start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="hang_at_step" valueReference="6" causality="parameter" variability="fixed">
      <Integer start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="fatal_at_step" valueReference="7" causality="parameter" variability="fixed">
      <Integer start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="discard_at_step" valueReference="8" causality="parameter" variability="fixed">
      <Integer start="-1"/>
    </ScalarVariable>
    <ScalarVariable name="positive" valueReference="9" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="steps" valueReference="10" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="4"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="4"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
