<?xml version="1.0" encoding="UTF-8"?>
<!-- Every FMI 3.0 variable type passed from an input to an output, as a test
     model for importers is commonly laid out. -->
<fmiModelDescription
  fmiVersion="3.0"
  modelName="Passthrough"
  description="Inputs copied to outputs, one pair per type"
  generationTool="hand-written"
  generationDateAndTime="2025-01-02T03:04:05Z"
  instantiationToken="{3f1e2d4c-5b6a-4978-8a9b-0c1d2e3f4a5b}">

  <ModelExchange modelIdentifier="Passthrough" canGetAndSetFMUState="true" canSerializeFMUState="true"/>

  <CoSimulation
    modelIdentifier="Passthrough"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"
    canHandleVariableCommunicationStepSize="true"
    providesIntermediateUpdate="true"
    canReturnEarlyAfterIntermediateUpdate="true"
    fixedInternalStepSize="0.125"
    hasEventMode="true"/>

  <TypeDefinitions>
    <EnumerationType name="Option">
      <Item name="first" value="1" description="the first choice"/>
      <Item name="second" value="2"/>
      <Item name="far" value="-9223372036854775808"/>
    </EnumerationType>
    <BinaryType name="Blob" mimeType="application/octet-stream" maxSize="16"/>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents" description="Events"/>
    <Category name="logStatusError"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="2"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float32 name="Float32_continuous_input" valueReference="1" causality="input" start="0.1"/>
    <Float32 name="Float32_continuous_output" valueReference="2" causality="output"/>
    <Float32 name="Float32_discrete_input" valueReference="3" causality="input" variability="discrete" start="3.4028235e38"/>
    <Float32 name="Float32_discrete_output" valueReference="4" causality="output" variability="discrete"/>
    <Float64 name="Float64_fixed_parameter" valueReference="5" causality="parameter" variability="fixed" start="0"/>
    <Float64 name="Float64_tunable_parameter" valueReference="6" causality="parameter" variability="tunable" start="-INF"/>
    <Float64 name="Float64_continuous_input" valueReference="7" causality="input" start="0.1" min="-1" max="1" nominal="0.5">
      <Alias name="Float64_alias" description="the same input"/>
    </Float64>
    <Float64 name="Float64_continuous_output" valueReference="8" causality="output"/>
    <Float64 name="Float64_discrete_input" valueReference="9" causality="input" variability="discrete" start="0"/>
    <Float64 name="Float64_discrete_output" valueReference="10" causality="output" variability="discrete"/>
    <Int8 name="Int8_input" valueReference="11" causality="input" start="-128"/>
    <Int8 name="Int8_output" valueReference="12" causality="output"/>
    <UInt8 name="UInt8_input" valueReference="13" causality="input" start="255"/>
    <UInt8 name="UInt8_output" valueReference="14" causality="output"/>
    <Int16 name="Int16_input" valueReference="15" causality="input" start="-32768"/>
    <Int16 name="Int16_output" valueReference="16" causality="output"/>
    <UInt16 name="UInt16_input" valueReference="17" causality="input" start="65535"/>
    <UInt16 name="UInt16_output" valueReference="18" causality="output"/>
    <Int32 name="Int32_input" valueReference="19" causality="input" start="-2147483648" min="-2147483648" max="2147483647"/>
    <Int32 name="Int32_output" valueReference="20" causality="output"/>
    <UInt32 name="UInt32_input" valueReference="21" causality="input" start="4294967295"/>
    <UInt32 name="UInt32_output" valueReference="22" causality="output"/>
    <Int64 name="Int64_input" valueReference="23" causality="input" start="9007199254740993"/>
    <Int64 name="Int64_output" valueReference="24" causality="output"/>
    <UInt64 name="UInt64_input" valueReference="25" causality="input" start="18446744073709551615"/>
    <UInt64 name="UInt64_output" valueReference="26" causality="output"/>
    <Boolean name="Boolean_input" valueReference="27" causality="input" start="true"/>
    <Boolean name="Boolean_output" valueReference="28" causality="output" initial="calculated"/>
    <String name="String_parameter" valueReference="29" causality="parameter" variability="fixed">
      <Start value="Set me!"/>
    </String>
    <Binary name="Binary_input" valueReference="30" causality="input" declaredType="Blob">
      <Start value="666f6f"/>
    </Binary>
    <Binary name="Binary_output" valueReference="31" causality="output" mimeType="text/plain"/>
    <Enumeration name="Enumeration_input" valueReference="32" causality="input" declaredType="Option" start="1"/>
    <Enumeration name="Enumeration_output" valueReference="33" causality="output" declaredType="Option"/>
    <Float64 name="Float64_vector" valueReference="34" causality="parameter" variability="tunable" start="1 2.5 -3">
      <Dimension start="3"/>
    </Float64>
    <Boolean name="Boolean_matrix" valueReference="35" causality="parameter" variability="fixed" start="true false 1 0">
      <Dimension start="2"/>
      <Dimension start="2"/>
    </Boolean>
    <String name="String_vector" valueReference="36" causality="parameter" variability="fixed">
      <Dimension start="2"/>
      <Start value="a"/>
      <Start value="b c"/>
    </String>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="2" dependencies="1"/>
    <Output valueReference="4" dependencies="3" dependenciesKind="dependent"/>
    <Output valueReference="8" dependencies="7"/>
    <Output valueReference="10" dependencies="9"/>
    <Output valueReference="12" dependencies="11"/>
    <Output valueReference="14" dependencies="13"/>
    <Output valueReference="16" dependencies="15"/>
    <Output valueReference="18" dependencies="17"/>
    <Output valueReference="20" dependencies="19"/>
    <Output valueReference="22" dependencies="21"/>
    <Output valueReference="24" dependencies="23"/>
    <Output valueReference="26" dependencies="25"/>
    <Output valueReference="28" dependencies="27"/>
    <Output valueReference="31" dependencies="30"/>
    <Output valueReference="33" dependencies="32"/>
    <InitialUnknown valueReference="2" dependencies=""/>
  </ModelStructure>

</fmiModelDescription>
