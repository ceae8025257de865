<?xml version="1.0" encoding="UTF-8"?>
<!-- Periodic and triggered clocks with clocked variables and a clocked state. -->
<fmiModelDescription fmiVersion="3.0" modelName="ClockedCounter" instantiationToken="{77f0c2a1-9b3e-4d5c-8a7b-6e5f4d3c2b1a}">
  <CoSimulation modelIdentifier="ClockedCounter" hasEventMode="true" mightReturnEarlyFromDoStep="true" providesEvaluateDiscreteStates="true"/>
  <ScheduledExecution modelIdentifier="ClockedCounter" canBeInstantiatedOnlyOncePerProcess="true"/>
  <TypeDefinitions>
    <ClockType name="Tick" intervalVariability="constant" intervalDecimal="0.5" priority="1"/>
  </TypeDefinitions>
  <DefaultExperiment stopTime="3" stepSize="0.5"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Clock name="tick" valueReference="1" causality="input" declaredType="Tick"/>
    <Clock name="fast" valueReference="2" causality="input" intervalVariability="fixed" intervalCounter="1" resolution="1000" shiftCounter="0" priority="0" canBeDeactivated="true"/>
    <Clock name="alarm" valueReference="3" causality="output" intervalVariability="triggered" priority="2" supportsFraction="true" shiftDecimal="0.25"/>
    <Int32 name="count" valueReference="4" causality="output" variability="discrete" clocks="1" previous="5" initial="exact" start="0"/>
    <Int32 name="previous_count" valueReference="5" causality="local" variability="discrete" clocks="1"/>
    <Int64 name="total" valueReference="6" causality="output" clocks="1 2" intermediateUpdate="true"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3"/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="6" dependencies="4" dependenciesKind="discrete"/>
    <ClockedState valueReference="4"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
