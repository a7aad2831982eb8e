// IFC++ value types whose m_value is a double (MEPACK_IFC_REAL) or an int (MEPACK_IFC_INT).
// Listed from /usr/include/ifcpp/IFC4/include (grep for 'double m_value;' / 'int m_value;'), so that
// values are read at full precision: IFC++'s own STEP text keeps only 6 significant digits.
#ifdef MEPACK_IFC_VALUE_INCLUDES
#include <ifcpp/IFC4/include/IfcAbsorbedDoseMeasure.h>
#include <ifcpp/IFC4/include/IfcAccelerationMeasure.h>
#include <ifcpp/IFC4/include/IfcAmountOfSubstanceMeasure.h>
#include <ifcpp/IFC4/include/IfcAngularVelocityMeasure.h>
#include <ifcpp/IFC4/include/IfcAreaDensityMeasure.h>
#include <ifcpp/IFC4/include/IfcAreaMeasure.h>
#include <ifcpp/IFC4/include/IfcContextDependentMeasure.h>
#include <ifcpp/IFC4/include/IfcCurvatureMeasure.h>
#include <ifcpp/IFC4/include/IfcDoseEquivalentMeasure.h>
#include <ifcpp/IFC4/include/IfcDynamicViscosityMeasure.h>
#include <ifcpp/IFC4/include/IfcElectricCapacitanceMeasure.h>
#include <ifcpp/IFC4/include/IfcElectricChargeMeasure.h>
#include <ifcpp/IFC4/include/IfcElectricConductanceMeasure.h>
#include <ifcpp/IFC4/include/IfcElectricCurrentMeasure.h>
#include <ifcpp/IFC4/include/IfcElectricResistanceMeasure.h>
#include <ifcpp/IFC4/include/IfcElectricVoltageMeasure.h>
#include <ifcpp/IFC4/include/IfcEnergyMeasure.h>
#include <ifcpp/IFC4/include/IfcForceMeasure.h>
#include <ifcpp/IFC4/include/IfcFrequencyMeasure.h>
#include <ifcpp/IFC4/include/IfcHeatFluxDensityMeasure.h>
#include <ifcpp/IFC4/include/IfcHeatingValueMeasure.h>
#include <ifcpp/IFC4/include/IfcIlluminanceMeasure.h>
#include <ifcpp/IFC4/include/IfcInductanceMeasure.h>
#include <ifcpp/IFC4/include/IfcIonConcentrationMeasure.h>
#include <ifcpp/IFC4/include/IfcIsothermalMoistureCapacityMeasure.h>
#include <ifcpp/IFC4/include/IfcKinematicViscosityMeasure.h>
#include <ifcpp/IFC4/include/IfcLengthMeasure.h>
#include <ifcpp/IFC4/include/IfcLinearForceMeasure.h>
#include <ifcpp/IFC4/include/IfcLinearMomentMeasure.h>
#include <ifcpp/IFC4/include/IfcLinearStiffnessMeasure.h>
#include <ifcpp/IFC4/include/IfcLinearVelocityMeasure.h>
#include <ifcpp/IFC4/include/IfcLuminousFluxMeasure.h>
#include <ifcpp/IFC4/include/IfcLuminousIntensityDistributionMeasure.h>
#include <ifcpp/IFC4/include/IfcLuminousIntensityMeasure.h>
#include <ifcpp/IFC4/include/IfcMagneticFluxDensityMeasure.h>
#include <ifcpp/IFC4/include/IfcMagneticFluxMeasure.h>
#include <ifcpp/IFC4/include/IfcMassDensityMeasure.h>
#include <ifcpp/IFC4/include/IfcMassFlowRateMeasure.h>
#include <ifcpp/IFC4/include/IfcMassMeasure.h>
#include <ifcpp/IFC4/include/IfcMassPerLengthMeasure.h>
#include <ifcpp/IFC4/include/IfcModulusOfElasticityMeasure.h>
#include <ifcpp/IFC4/include/IfcModulusOfLinearSubgradeReactionMeasure.h>
#include <ifcpp/IFC4/include/IfcModulusOfRotationalSubgradeReactionMeasure.h>
#include <ifcpp/IFC4/include/IfcModulusOfSubgradeReactionMeasure.h>
#include <ifcpp/IFC4/include/IfcMoistureDiffusivityMeasure.h>
#include <ifcpp/IFC4/include/IfcMolecularWeightMeasure.h>
#include <ifcpp/IFC4/include/IfcMomentOfInertiaMeasure.h>
#include <ifcpp/IFC4/include/IfcMonetaryMeasure.h>
#include <ifcpp/IFC4/include/IfcPHMeasure.h>
#include <ifcpp/IFC4/include/IfcParameterValue.h>
#include <ifcpp/IFC4/include/IfcPlanarForceMeasure.h>
#include <ifcpp/IFC4/include/IfcPlaneAngleMeasure.h>
#include <ifcpp/IFC4/include/IfcPowerMeasure.h>
#include <ifcpp/IFC4/include/IfcPressureMeasure.h>
#include <ifcpp/IFC4/include/IfcRadioActivityMeasure.h>
#include <ifcpp/IFC4/include/IfcRatioMeasure.h>
#include <ifcpp/IFC4/include/IfcReal.h>
#include <ifcpp/IFC4/include/IfcRotationalFrequencyMeasure.h>
#include <ifcpp/IFC4/include/IfcRotationalMassMeasure.h>
#include <ifcpp/IFC4/include/IfcRotationalStiffnessMeasure.h>
#include <ifcpp/IFC4/include/IfcSectionModulusMeasure.h>
#include <ifcpp/IFC4/include/IfcSectionalAreaIntegralMeasure.h>
#include <ifcpp/IFC4/include/IfcShearModulusMeasure.h>
#include <ifcpp/IFC4/include/IfcSolidAngleMeasure.h>
#include <ifcpp/IFC4/include/IfcSoundPowerLevelMeasure.h>
#include <ifcpp/IFC4/include/IfcSoundPowerMeasure.h>
#include <ifcpp/IFC4/include/IfcSoundPressureLevelMeasure.h>
#include <ifcpp/IFC4/include/IfcSoundPressureMeasure.h>
#include <ifcpp/IFC4/include/IfcSpecificHeatCapacityMeasure.h>
#include <ifcpp/IFC4/include/IfcSpecularExponent.h>
#include <ifcpp/IFC4/include/IfcSpecularRoughness.h>
#include <ifcpp/IFC4/include/IfcTemperatureGradientMeasure.h>
#include <ifcpp/IFC4/include/IfcTemperatureRateOfChangeMeasure.h>
#include <ifcpp/IFC4/include/IfcThermalAdmittanceMeasure.h>
#include <ifcpp/IFC4/include/IfcThermalConductivityMeasure.h>
#include <ifcpp/IFC4/include/IfcThermalExpansionCoefficientMeasure.h>
#include <ifcpp/IFC4/include/IfcThermalResistanceMeasure.h>
#include <ifcpp/IFC4/include/IfcThermalTransmittanceMeasure.h>
#include <ifcpp/IFC4/include/IfcThermodynamicTemperatureMeasure.h>
#include <ifcpp/IFC4/include/IfcTimeMeasure.h>
#include <ifcpp/IFC4/include/IfcTorqueMeasure.h>
#include <ifcpp/IFC4/include/IfcVaporPermeabilityMeasure.h>
#include <ifcpp/IFC4/include/IfcVolumeMeasure.h>
#include <ifcpp/IFC4/include/IfcVolumetricFlowRateMeasure.h>
#include <ifcpp/IFC4/include/IfcWarpingConstantMeasure.h>
#include <ifcpp/IFC4/include/IfcWarpingMomentMeasure.h>
#include <ifcpp/IFC4/include/IfcCardinalPointReference.h>
#include <ifcpp/IFC4/include/IfcCountMeasure.h>
#include <ifcpp/IFC4/include/IfcDayInMonthNumber.h>
#include <ifcpp/IFC4/include/IfcDayInWeekNumber.h>
#include <ifcpp/IFC4/include/IfcDimensionCount.h>
#include <ifcpp/IFC4/include/IfcInteger.h>
#include <ifcpp/IFC4/include/IfcIntegerCountRateMeasure.h>
#include <ifcpp/IFC4/include/IfcMonthInYearNumber.h>
#include <ifcpp/IFC4/include/IfcNumericMeasure.h>
#include <ifcpp/IFC4/include/IfcTimeStamp.h>
#else
MEPACK_IFC_REAL(IfcAbsorbedDoseMeasure)
MEPACK_IFC_REAL(IfcAccelerationMeasure)
MEPACK_IFC_REAL(IfcAmountOfSubstanceMeasure)
MEPACK_IFC_REAL(IfcAngularVelocityMeasure)
MEPACK_IFC_REAL(IfcAreaDensityMeasure)
MEPACK_IFC_REAL(IfcAreaMeasure)
MEPACK_IFC_REAL(IfcContextDependentMeasure)
MEPACK_IFC_REAL(IfcCurvatureMeasure)
MEPACK_IFC_REAL(IfcDoseEquivalentMeasure)
MEPACK_IFC_REAL(IfcDynamicViscosityMeasure)
MEPACK_IFC_REAL(IfcElectricCapacitanceMeasure)
MEPACK_IFC_REAL(IfcElectricChargeMeasure)
MEPACK_IFC_REAL(IfcElectricConductanceMeasure)
MEPACK_IFC_REAL(IfcElectricCurrentMeasure)
MEPACK_IFC_REAL(IfcElectricResistanceMeasure)
MEPACK_IFC_REAL(IfcElectricVoltageMeasure)
MEPACK_IFC_REAL(IfcEnergyMeasure)
MEPACK_IFC_REAL(IfcForceMeasure)
MEPACK_IFC_REAL(IfcFrequencyMeasure)
MEPACK_IFC_REAL(IfcHeatFluxDensityMeasure)
MEPACK_IFC_REAL(IfcHeatingValueMeasure)
MEPACK_IFC_REAL(IfcIlluminanceMeasure)
MEPACK_IFC_REAL(IfcInductanceMeasure)
MEPACK_IFC_REAL(IfcIonConcentrationMeasure)
MEPACK_IFC_REAL(IfcIsothermalMoistureCapacityMeasure)
MEPACK_IFC_REAL(IfcKinematicViscosityMeasure)
MEPACK_IFC_REAL(IfcLengthMeasure)
MEPACK_IFC_REAL(IfcLinearForceMeasure)
MEPACK_IFC_REAL(IfcLinearMomentMeasure)
MEPACK_IFC_REAL(IfcLinearStiffnessMeasure)
MEPACK_IFC_REAL(IfcLinearVelocityMeasure)
MEPACK_IFC_REAL(IfcLuminousFluxMeasure)
MEPACK_IFC_REAL(IfcLuminousIntensityDistributionMeasure)
MEPACK_IFC_REAL(IfcLuminousIntensityMeasure)
MEPACK_IFC_REAL(IfcMagneticFluxDensityMeasure)
MEPACK_IFC_REAL(IfcMagneticFluxMeasure)
MEPACK_IFC_REAL(IfcMassDensityMeasure)
MEPACK_IFC_REAL(IfcMassFlowRateMeasure)
MEPACK_IFC_REAL(IfcMassMeasure)
MEPACK_IFC_REAL(IfcMassPerLengthMeasure)
MEPACK_IFC_REAL(IfcModulusOfElasticityMeasure)
MEPACK_IFC_REAL(IfcModulusOfLinearSubgradeReactionMeasure)
MEPACK_IFC_REAL(IfcModulusOfRotationalSubgradeReactionMeasure)
MEPACK_IFC_REAL(IfcModulusOfSubgradeReactionMeasure)
MEPACK_IFC_REAL(IfcMoistureDiffusivityMeasure)
MEPACK_IFC_REAL(IfcMolecularWeightMeasure)
MEPACK_IFC_REAL(IfcMomentOfInertiaMeasure)
MEPACK_IFC_REAL(IfcMonetaryMeasure)
MEPACK_IFC_REAL(IfcPHMeasure)
MEPACK_IFC_REAL(IfcParameterValue)
MEPACK_IFC_REAL(IfcPlanarForceMeasure)
MEPACK_IFC_REAL(IfcPlaneAngleMeasure)
MEPACK_IFC_REAL(IfcPowerMeasure)
MEPACK_IFC_REAL(IfcPressureMeasure)
MEPACK_IFC_REAL(IfcRadioActivityMeasure)
MEPACK_IFC_REAL(IfcRatioMeasure)
MEPACK_IFC_REAL(IfcReal)
MEPACK_IFC_REAL(IfcRotationalFrequencyMeasure)
MEPACK_IFC_REAL(IfcRotationalMassMeasure)
MEPACK_IFC_REAL(IfcRotationalStiffnessMeasure)
MEPACK_IFC_REAL(IfcSectionModulusMeasure)
MEPACK_IFC_REAL(IfcSectionalAreaIntegralMeasure)
MEPACK_IFC_REAL(IfcShearModulusMeasure)
MEPACK_IFC_REAL(IfcSolidAngleMeasure)
MEPACK_IFC_REAL(IfcSoundPowerLevelMeasure)
MEPACK_IFC_REAL(IfcSoundPowerMeasure)
MEPACK_IFC_REAL(IfcSoundPressureLevelMeasure)
MEPACK_IFC_REAL(IfcSoundPressureMeasure)
MEPACK_IFC_REAL(IfcSpecificHeatCapacityMeasure)
MEPACK_IFC_REAL(IfcSpecularExponent)
MEPACK_IFC_REAL(IfcSpecularRoughness)
MEPACK_IFC_REAL(IfcTemperatureGradientMeasure)
MEPACK_IFC_REAL(IfcTemperatureRateOfChangeMeasure)
MEPACK_IFC_REAL(IfcThermalAdmittanceMeasure)
MEPACK_IFC_REAL(IfcThermalConductivityMeasure)
MEPACK_IFC_REAL(IfcThermalExpansionCoefficientMeasure)
MEPACK_IFC_REAL(IfcThermalResistanceMeasure)
MEPACK_IFC_REAL(IfcThermalTransmittanceMeasure)
MEPACK_IFC_REAL(IfcThermodynamicTemperatureMeasure)
MEPACK_IFC_REAL(IfcTimeMeasure)
MEPACK_IFC_REAL(IfcTorqueMeasure)
MEPACK_IFC_REAL(IfcVaporPermeabilityMeasure)
MEPACK_IFC_REAL(IfcVolumeMeasure)
MEPACK_IFC_REAL(IfcVolumetricFlowRateMeasure)
MEPACK_IFC_REAL(IfcWarpingConstantMeasure)
MEPACK_IFC_REAL(IfcWarpingMomentMeasure)
MEPACK_IFC_INT(IfcCardinalPointReference)
MEPACK_IFC_INT(IfcCountMeasure)
MEPACK_IFC_INT(IfcDayInMonthNumber)
MEPACK_IFC_INT(IfcDayInWeekNumber)
MEPACK_IFC_INT(IfcDimensionCount)
MEPACK_IFC_INT(IfcInteger)
MEPACK_IFC_INT(IfcIntegerCountRateMeasure)
MEPACK_IFC_INT(IfcMonthInYearNumber)
MEPACK_IFC_INT(IfcNumericMeasure)
MEPACK_IFC_INT(IfcTimeStamp)
#endif
