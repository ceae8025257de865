<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Toy3" instantiationToken="@TOKEN@" generationTool="gcc by hand" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Toy3" canHandleVariableCommunicationStepSize="true"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <Float64Type name="Time" unit="s"/>
    <EnumerationType name="Mode">
      <Item name="lag" value="1"/>
      <Item name="integrator" value="2"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="13" causality="independent" variability="continuous"/>
    <Float64 name="T" valueReference="0" causality="parameter" variability="fixed" start="1" declaredType="Time"/>
    <Float64 name="x0" valueReference="1" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="u" valueReference="2" causality="input" start="0"/>
    <Float64 name="y" valueReference="3" causality="output"/>
    <Int32 name="offset" valueReference="4" causality="input" start="0"/>
    <Int32 name="stop_after" valueReference="5" causality="parameter" variability="fixed" start="0"/>
    <Int32 name="steps" valueReference="6" causality="output"/>
    <Int32 name="label_length" valueReference="7" causality="output"/>
    <Boolean name="positive" valueReference="8" causality="output"/>
    <Boolean name="hold" valueReference="9" causality="input" start="false"/>
    <String name="label" valueReference="10" causality="parameter" variability="fixed">
      <Start value="toy"/>
    </String>
    <Enumeration name="mode" valueReference="11" causality="parameter" variability="fixed" declaredType="Mode" start="1"/>
    <Float32 name="y32" valueReference="12" causality="output"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="6"/>
    <Output valueReference="7"/>
    <Output valueReference="8"/>
    <Output valueReference="12"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="12"/>
  </ModelStructure>
</fmiModelDescription>
