<?xml version="1.0" encoding="UTF-8"?>
<!-- A linear system x' = A x + B u, y = C x + D u whose sizes are structural
     parameters. -->
<fmiModelDescription fmiVersion="3.0" modelName="LinearSystem" instantiationToken="{0d9a7b1c-2e3f-4a5b-9c8d-7e6f5a4b3c2d}" variableNamingConvention="structured">
  <ModelExchange modelIdentifier="LinearSystem" providesDirectionalDerivatives="true" needsCompletedIntegratorStep="true"/>
  <CoSimulation modelIdentifier="LinearSystem" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="1" recommendedIntermediateInputSmoothness="-1"/>
  <DefaultExperiment startTime="0" stopTime="10" tolerance="1e-6"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="m" valueReference="1" description="inputs" causality="structuralParameter" variability="fixed" start="2" min="0" max="5"/>
    <UInt64 name="n" valueReference="2" description="states" causality="structuralParameter" variability="fixed" start="2"/>
    <UInt64 name="r" valueReference="3" description="outputs" causality="structuralParameter" variability="fixed" start="1"/>
    <Float64 name="A" valueReference="4" causality="parameter" variability="tunable" start="0 1 -2 -0.5">
      <Dimension valueReference="2"/>
      <Dimension valueReference="2"/>
    </Float64>
    <Float64 name="B" valueReference="5" causality="parameter" variability="tunable" start="0 0 1 1">
      <Dimension valueReference="2"/>
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="C" valueReference="6" causality="parameter" variability="tunable" start="1 0">
      <Dimension valueReference="3"/>
      <Dimension valueReference="2"/>
    </Float64>
    <Float64 name="D" valueReference="7" causality="parameter" variability="tunable" start="0 0">
      <Dimension valueReference="3"/>
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="u" valueReference="8" causality="input" start="1 2">
      <Dimension valueReference="1"/>
    </Float64>
    <Float64 name="y" valueReference="9" causality="output">
      <Dimension valueReference="3"/>
    </Float64>
    <Float64 name="x" valueReference="10" causality="local" initial="exact" start="0 0">
      <Dimension valueReference="2"/>
    </Float64>
    <Float64 name="der(x)" valueReference="11" causality="local" derivative="10">
      <Dimension valueReference="2"/>
    </Float64>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="9" dependencies="6 7 8 10"/>
    <ContinuousStateDerivative valueReference="11" dependencies="4 5 8 10"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="11"/>
  </ModelStructure>
</fmiModelDescription>
